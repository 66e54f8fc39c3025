// Problem documents and the status map.
#include "http/problem.h"

#include <utility>

#include "http/edge_status.h"
#include "http/log.h"

namespace imucal {

int HttpStatus(StatusCode code) {
  // core's codes and the edge's (an open set past core's: a table, not a switch).
  static constexpr std::pair<StatusCode, int> kStatuses[] = {
      {StatusCode::kOk, kHttpOk},
      {StatusCode::kMalformed, 400},
      {edge::kUnauthenticated, 401},
      {edge::kPermissionDenied, 403},
      {StatusCode::kNotFound, 404},
      {edge::kMethodNotAllowed, 405},
      {edge::kTimeout, 408},
      {StatusCode::kConflict, 409},
      {edge::kLengthRequired, 411},
      {edge::kTooLarge, 413},
      {edge::kTargetTooLong, 414},
      {edge::kUnsupportedMedia, 415},
      {edge::kExpectationFailed, 417},
      {StatusCode::kInvalidInput, 422},
      {edge::kHeadTooLarge, 431},
      {StatusCode::kInternal, 500},
      {edge::kNotImplemented, 501},
      {StatusCode::kUnavailable, 503},
      {edge::kVersionNotSupported, 505},
  };
  for (const auto& [c, status] : kStatuses) {
    if (c == code) return status;
  }
  return 500;
}

const char* StatusTitle(int status) {
  switch (status) {
    case kHttpContinue: return "Continue";
    case kHttpOk: return "OK";
    case kHttpCreated: return "Created";
    case kHttpNotModified: return "Not Modified";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 409: return "Conflict";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 414: return "URI Too Long";
    case 415: return "Unsupported Media Type";
    case 417: return "Expectation Failed";
    case 422: return "Unprocessable Content";
    case 431: return "Request Header Fields Too Large";
    case 501: return "Not Implemented";
    case 503: return "Service Unavailable";
    case 505: return "HTTP Version Not Supported";
    default: break;
  }
  return status >= 500 ? "Internal Server Error" : "Error";
}

Reply Reply::Json(const nlohmann::json& body) {
  return Reply{HttpStatus(StatusCode::kOk), "application/json", Dump(body), {}};
}

Reply Reply::Created(const nlohmann::json& body, std::string location) {
  Reply r{kHttpCreated, "application/json", Dump(body), {}};
  return std::move(r.Header("Location", std::move(location)));
}

Reply Reply::Content(std::string body, std::string content_type) {
  return Reply{HttpStatus(StatusCode::kOk), std::move(content_type), std::move(body), {}};
}

Reply Reply::NotModified() { return Reply{kHttpNotModified, "", "", {}}; }

Reply& Reply::Header(std::string name, std::string value) {
  headers.emplace_back(std::move(name), std::move(value));
  return *this;
}

Reply& Reply::AddVary(std::string_view field) {
  for (auto& [name, value] : headers) {
    if (name == "Vary") {
      value += ", ";
      value += field;
      return *this;
    }
  }
  return Header("Vary", std::string(field));
}

std::string_view Reply::HeaderValue(std::string_view name) const {
  for (const auto& [n, v] : headers) {
    if (n == name) return v;
  }
  return {};
}

Reply Problem(const Status& status) {
  std::string detail = status.message();
  if (status.code() == StatusCode::kInternal) {
    Log(LogLevel::kError, "internal error", {{"cause", status.message()}});
    detail = "internal error; the server's log has the cause";
  }
  const int code = HttpStatus(status.code());
  const nlohmann::json problem = {
      {"type", "about:blank"}, {"title", StatusTitle(code)}, {"status", code}, {"detail", detail}};
  Reply r{code, "application/problem+json", Dump(problem), {}};
  if (status.code() == edge::kUnauthenticated) {
    r.Header("WWW-Authenticate", "Bearer realm=\"imucal\"");
  } else if (status.code() == StatusCode::kUnavailable) {
    r.Header("Retry-After", "1");
  }
  return r;
}

}  // namespace imucal
