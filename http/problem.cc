// Problem documents and the status map.
#include "http/problem.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <utility>

#include "http/edge_status.h"

namespace imucal {

int HttpStatus(StatusCode code) {
  if (code == StatusCode::kOk) return kHttpOk;
  for (const ProblemType& t : ProblemTypes()) {
    if (t.code == code) return t.status;
  }
  return 500;
}

const char* StatusTitle(int status) {
  switch (status) {
    case kHttpContinue: return "Continue";
    case kHttpOk: return "OK";
    case kHttpCreated: return "Created";
    case kHttpNoContent: return "No Content";
    case kHttpNotModified: return "Not Modified";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 409: return "Conflict";
    case 411: return "Length Required";
    case 413: return "Payload Too Large";
    case 414: return "URI Too Long";
    case 415: return "Unsupported Media Type";
    case 417: return "Expectation Failed";
    case 422: return "Unprocessable Entity";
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

// core's codes and the edge's (an open set past core's: a table, not a switch).
const std::vector<ProblemType>& ProblemTypes() {
  static const std::vector<ProblemType> types = {
      {StatusCode::kMalformed, 400, "malformed",
       "The request is not well-formed: its head, its query, the framing of its body, or a "
       "field or document in it. The detail says what and where; send it corrected."},
      {edge::kUnauthenticated, 401, "unauthenticated",
       "No API key was sent, or the one sent is not valid (unknown, revoked or mistyped). "
       "Send Authorization: Bearer imk_... with a key from `imucald keys add`."},
      {edge::kPermissionDenied, 403, "permission-denied",
       "The key is valid but its scope does not allow this: reads need read, uploads write, "
       "release, reject and profiles admin."},
      {StatusCode::kNotFound, 404, "not-found",
       "No such resource: an unknown path, device, run or file. The API is described at "
       "/openapi.json."},
      {edge::kMethodNotAllowed, 405, "method-not-allowed",
       "The path exists but not with this method; the Allow header lists the methods it takes."},
      {edge::kTimeout, 408, "timeout",
       "The request did not arrive in time: its head or body stalled, or came slower than the "
       "server's minimum rate. Send it again."},
      {StatusCode::kConflict, 409, "conflict",
       "The request contradicts what is stored (a run released or rejected already, say). "
       "Read the resource again and decide."},
      {edge::kLengthRequired, 411, "length-required",
       "A body was sent without a Content-Length (chunked): send its length."},
      {edge::kTooLarge, 413, "too-large",
       "The body is larger than the server accepts (imucald --max-upload-mb)."},
      {edge::kTargetTooLong, 414, "target-too-long", "The request line is longer than 8192 bytes."},
      {edge::kUnsupportedMedia, 415, "unsupported-media-type",
       "The body's Content-Type or Content-Encoding is not one this route accepts: "
       "uploads are multipart/form-data or application/json, uncompressed."},
      {edge::kExpectationFailed, 417, "expectation-failed",
       "An Expect field other than 100-continue was sent."},
      {StatusCode::kInvalidInput, 422, "invalid-input",
       "The request is well-formed but its data cannot be used: a field out of bounds, or "
       "recordings that cannot be calibrated. The detail says why; `errors` points at the "
       "field at fault when there is one."},
      {edge::kHeadTooLarge, 431, "head-too-large",
       "The request has too many header fields (over 100), a field line over 8192 bytes, or a "
       "head over 64 KiB."},
      {StatusCode::kInternal, 500, "internal",
       "A fault of the server's. Its log has the cause under the answer's request id; report "
       "it with that id."},
      {edge::kNotImplemented, 501, "not-implemented", "The method is not one this server knows."},
      {StatusCode::kUnavailable, 503, "unavailable",
       "The server cannot answer now (its database is busy, full or gone, it has as many "
       "connections as it takes, or it is stopping). Retry after Retry-After seconds."},
      {edge::kVersionNotSupported, 505, "version-not-supported",
       "The request is not HTTP/1.1 or HTTP/1.0."},
  };
  return types;
}

namespace {

// A JSON Pointer in URI fragment form (RFC 6901 §6): "#" and the pointer with
// every byte a fragment does not allow percent-encoded (RFC 3986 §3.5).
std::string Fragment(std::string_view pointer) {
  std::string out(1, '#');
  for (unsigned char c : pointer) {
    if (std::isalnum(c) || std::strchr("-._~!$&'()*+,;=:@/?", c) != nullptr) {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += "0123456789ABCDEF"[c >> 4];
      out += "0123456789ABCDEF"[c & 15];
    }
  }
  return out;
}

}  // namespace

Reply Problem(const Status& status) {
  const auto type = std::find_if(ProblemTypes().begin(), ProblemTypes().end(),
                                 [&](const ProblemType& t) { return t.code == status.code(); });
  const int code = type == ProblemTypes().end() ? 500 : type->status;
  nlohmann::json problem = {
      {"type", type == ProblemTypes().end() ? std::string("about:blank")
                                            : std::string("/problems/") + type->name},
      {"title", StatusTitle(code)},
      {"status", code},
      {"detail", status.code() == StatusCode::kInternal
                     ? "internal error; the server's log has the cause under this request_id"
                     : status.message()}};
  if (!status.pointer().empty() && status.code() != StatusCode::kInternal) {
    problem["errors"] = {{{"detail", status.message()}, {"pointer", Fragment(status.pointer())}}};
  }
  Reply r{code, "application/problem+json", Dump(problem), {}};
  if (status.code() == StatusCode::kInternal || status.code() == StatusCode::kUnavailable) {
    r.cause = status.message();  // the server's own trouble, not the client's request
  }
  if (status.code() == edge::kUnauthenticated) {
    r.Header("WWW-Authenticate", "Bearer realm=\"imucal\"");
  } else if (status.code() == StatusCode::kUnavailable) {
    r.Header("Retry-After", "1");
  }
  return r;
}

}  // namespace imucal
