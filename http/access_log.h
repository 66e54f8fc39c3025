// The access log: one JSON object per request (time, level, request_id, remote,
// method, path, query, route, status, duration_ms, bytes_in, bytes_out, key_id,
// user_agent, trace_id, parent_id, span_id), the event line of a 5xx, and the ids
// that name a request.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace imucal {

// What names a request: its id (the client's X-Request-Id when it is a plain
// token of 1 to 64 letters, digits and "._:-", else 16 new hex digits), and, when
// the client sent a valid W3C traceparent (Trace Context, level 1), the trace it
// belongs to: the trace id, the client's span (parent_id) and this server's span
// for the request (span_id, new), all "" without one.
struct RequestIds {
  std::string request_id;
  std::string trace_id, parent_id, span_id, flags;

  static RequestIds Of(std::optional<std::string_view> request_id,
                       std::optional<std::string_view> traceparent);
  // The traceresponse field's value ("00-TRACE-SPAN-FLAGS", the server's span),
  // "" without a trace.
  std::string TraceResponse() const;
};

struct AccessRecord {
  const RequestIds& ids;
  std::string_view remote, method, target, route;  // target: path and query
  int status = 0;
  double duration_s = 0;  // from the request's head received to its response written
  std::uint64_t bytes_in = 0, bytes_out = 0;  // bodies: the declared request body, the response's
  std::string_view user_agent = {}, authorization = {};  // the request's fields, "" when absent
};

// The line for `record` at `now_unix_s` (UTC, milliseconds), without a newline.
// What comes from clients is escaped. `level` is info below 400, warn for 4xx,
// error for 5xx. `query` is the target's query ("" when none) with the values of
// parameters that could carry a secret (key, token, api_key, access_token,
// password, secret) as "***"; `key_id` the id of the key presented (ids are not
// secret), "" when none could be read; the user agent cut to 256 bytes.
std::string AccessLogLine(const AccessRecord& record, double now_unix_s);

// The event line of an answer the server's own trouble made (500, 503: a fault,
// a database busy, full or gone, too many connections, a stop): level error, the
// status and its cause (what a 500's body does not carry), with the request's
// ids. The access line of the same request follows it.
std::string ServerErrorLine(const RequestIds& ids, int status, std::string_view cause,
                            double now_unix_s);

}  // namespace imucal
