// Responses as the API builds them (Reply), and the one map of error codes to
// HTTP statuses: every error a client sees, from a malformed request head to an
// upload that cannot be calibrated, becomes a problem document (RFC 9457) here.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/status.h"
#include "domain/json_text.h"

namespace imucal {

// The statuses of answers that are not errors; errors have theirs from a
// StatusCode (HttpStatus).
inline constexpr int kHttpContinue = 100, kHttpOk = 200, kHttpCreated = 201,
                     kHttpNotModified = 304;

// A response before any HTTP library sees it. Content-Length and the connection
// fields are the server's to add.
struct Reply {
  int status = 0;
  std::string content_type;
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;

  static Reply Json(const nlohmann::json& body);                            // 200
  static Reply Created(const nlohmann::json& body, std::string location);   // 201, Location
  static Reply Content(std::string body, std::string content_type);         // 200
  static Reply NotModified();                                               // 304, no body
  Reply& Header(std::string name, std::string value);
  // Adds `field` to the reply's Vary (one Vary field, its names comma-separated).
  Reply& AddVary(std::string_view field);
  // The value of a header this reply carries, or "" (names as written here).
  std::string_view HeaderValue(std::string_view name) const;
};

// The HTTP status of an error code (kOk: 200).
int HttpStatus(StatusCode code);

// Standard reason phrase of an HTTP status ("Unprocessable Content", ...).
const char* StatusTitle(int status);

// A problem document for `status`, which must be an error. Its message is the
// detail, except for kInternal, whose message goes to the server's log and is
// replaced by a generic detail. 401 carries WWW-Authenticate, 503 Retry-After.
Reply Problem(const Status& status);

}  // namespace imucal
