// Problem documents.
#include "api/problem.h"

#include <iostream>

#include <nlohmann/json.hpp>

namespace imucal {

int HttpStatus(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return 200;
    case StatusCode::kInvalidInput: return 422;
    case StatusCode::kNotFound: return 404;
    case StatusCode::kConflict: return 409;
    case StatusCode::kInternal: break;
  }
  return 500;
}

const char* StatusTitle(int status) {
  switch (status) {
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 409: return "Conflict";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 415: return "Unsupported Media Type";
    case 422: return "Unprocessable Content";
    case 431: return "Request Header Fields Too Large";
    case 503: return "Service Unavailable";
    default: break;
  }
  return status >= 500 ? "Internal Server Error" : "Error";
}

void SetProblem(httplib::Response& res, int status, const std::string& detail) {
  res.status = status;
  const nlohmann::json problem = {{"type", "about:blank"},
                                  {"title", StatusTitle(status)},
                                  {"status", status},
                                  {"detail", detail}};
  // Details quote what clients sent, which need not be UTF-8.
  res.set_content(problem.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                  "application/problem+json");
}

void SetProblem(httplib::Response& res, const Status& status) {
  if (status.code() == StatusCode::kInternal) {
    std::cerr << "imucald: internal error: " << status.message() << std::endl;
    SetProblem(res, 500, "internal error; the server's log has the cause");
    return;
  }
  SetProblem(res, HttpStatus(status.code()), status.message());
}

}  // namespace imucal
