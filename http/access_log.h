// The access log: one JSON object per request (time, request_id, remote, method,
// path, route, status, duration_ms, bytes_in, bytes_out), and request ids.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace imucal {

struct AccessRecord {
  std::string_view request_id, remote, method, path, route;
  int status = 0;
  double duration_s = 0;  // from the request's head received to its response written
  std::uint64_t bytes_in = 0, bytes_out = 0;  // bodies: the declared request body, the response's
};

// The line for `record` at `now_unix_s` (UTC, milliseconds), without a newline.
// Method and path come from clients and are escaped.
std::string AccessLogLine(const AccessRecord& record, double now_unix_s);

// The client's X-Request-Id when it is a plain token (1 to 64 letters, digits and
// "._:-"), else a new random one of 16 hex digits.
std::string RequestId(std::optional<std::string_view> given);

}  // namespace imucal
