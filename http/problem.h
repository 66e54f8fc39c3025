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
                     kHttpNoContent = 204, kHttpNotModified = 304;

// A response before any HTTP library sees it. Content-Length and the connection
// fields are the server's to add.
struct Reply {
  int status = 0;
  std::string content_type;
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string cause = {};  // a 500's or 503's cause, for the server's log; never sent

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

// The reason phrase of an HTTP status, as cpp-httplib writes it on the status
// lines it sends ("Unprocessable Entity", "Payload Too Large"), so that every
// status line and every problem's title agree.
const char* StatusTitle(int status);

// A kind of problem: its `type` URI, served as a page that says what it means and
// what to do (GET /problems/{name}).
// Every error code has one, with its HTTP status: the one map of codes to statuses.
struct ProblemType {
  StatusCode code;
  int status;
  const char* name;  // "invalid-input": the type is "/problems/invalid-input"
  const char* meaning;  // what it means and what to do, for the page
};
const std::vector<ProblemType>& ProblemTypes();

// A problem document (RFC 9457) for `status`, which must be an error: `type` (the
// problem type's URI), `title` (the status line's phrase), `status`, `detail`
// (the message, except for kInternal's, which only the server's log gets) and,
// when one field is at fault, `errors`: [{detail, pointer}] with the field as a
// JSON Pointer in URI fragment form ("#/height_m"). The answer's `instance` and
// `request_id` are added as it leaves (HttpApi). 401 carries WWW-Authenticate,
// 503 Retry-After.
Reply Problem(const Status& status);

}  // namespace imucal
