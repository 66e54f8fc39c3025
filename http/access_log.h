// The access log: one JSON object per request (time, level, request_id, remote,
// method, path, query, route, status, duration_ms, bytes_in, bytes_out, key_id,
// user_agent), and request ids.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace imucal {

struct AccessRecord {
  std::string_view request_id, remote, method, target, route;  // target: path and query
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

// The client's X-Request-Id when it is a plain token (1 to 64 letters, digits and
// "._:-"), else a new random one of 16 hex digits.
std::string RequestId(std::optional<std::string_view> given);

}  // namespace imucal
