// application/problem+json responses (RFC 9457), and the one mapping of error
// codes to HTTP statuses.
#pragma once

#include <string>

#include "api/http.h"

#include "core/status.h"

namespace imucal {

// The HTTP status for an error code: 422 for input that parsed but cannot be
// used, 404, 409; 500 for kInternal.
int HttpStatus(StatusCode code);

// Fills res with status and a problem document; `detail` says what was wrong and
// where, in words a client can act on.
void SetProblem(httplib::Response& res, int status, const std::string& detail);

// From a Status: its message becomes the detail, except for kInternal, whose
// message goes to the server's log and is replaced by a generic detail.
void SetProblem(httplib::Response& res, const Status& status);

// Standard title of an HTTP status ("Unprocessable Content", ...).
const char* StatusTitle(int status);

}  // namespace imucal
