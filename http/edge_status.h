// The HTTP edge's own status codes (core/status.h leaves codes from
// kFirstFrontEndCode up to a front end): credentials, and what the edge refuses
// before a request reaches a handler. http/problem.cc maps each to its HTTP status.
#pragma once

#include "core/status.h"

namespace imucal::edge {

inline constexpr StatusCode kUnauthenticated = static_cast<StatusCode>(kFirstFrontEndCode + 0);  // no key, or not a valid one
inline constexpr StatusCode kPermissionDenied = static_cast<StatusCode>(kFirstFrontEndCode + 1);  // a key whose scope does not allow it
inline constexpr StatusCode kMethodNotAllowed = static_cast<StatusCode>(kFirstFrontEndCode + 2);  // a known path, another method
inline constexpr StatusCode kTimeout = static_cast<StatusCode>(kFirstFrontEndCode + 3);  // the request did not arrive in time
inline constexpr StatusCode kLengthRequired = static_cast<StatusCode>(kFirstFrontEndCode + 4);  // a body without a Content-Length
inline constexpr StatusCode kTooLarge = static_cast<StatusCode>(kFirstFrontEndCode + 5);  // a body over the limit
inline constexpr StatusCode kTargetTooLong = static_cast<StatusCode>(kFirstFrontEndCode + 6);  // a request line over the limit
inline constexpr StatusCode kUnsupportedMedia = static_cast<StatusCode>(kFirstFrontEndCode + 7);  // a content type or encoding not accepted
inline constexpr StatusCode kExpectationFailed = static_cast<StatusCode>(kFirstFrontEndCode + 8);  // an Expect other than 100-continue
inline constexpr StatusCode kHeadTooLarge = static_cast<StatusCode>(kFirstFrontEndCode + 9);  // too many header fields, or too long ones
inline constexpr StatusCode kNotImplemented = static_cast<StatusCode>(kFirstFrontEndCode + 10);  // a method the server does not know
inline constexpr StatusCode kVersionNotSupported = static_cast<StatusCode>(kFirstFrontEndCode + 11);  // an HTTP version other than 1.0 and 1.1

}  // namespace imucal::edge
