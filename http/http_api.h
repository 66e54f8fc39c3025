// The HTTP API of DESIGN.md ("The service") over a Store: the route table, and the
// three ways a request reaches a handler. Every request is routed and its key
// checked before its body is read, and every answer leaves through one path that
// adds the request id, the access-log line and the metrics.
//  - On cpp-httplib (Install): routing, auth and Expect: 100-continue are decided
//    in the library's hooks, then the handler runs on the body the library read.
//  - From memory (AnswerFromMemory): a request the server may answer on its event
//    threads, when everything its answer needs is cached; otherwise nullopt, and it
//    goes to the library on a worker.
//  - Refused on its head (Refusal): the server's framing refused it.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "http/access_log.h"
#include "http/http.h"
#include "http/routes.h"

namespace imucal {

// One route: method and path as the OpenAPI document writes them.
struct RouteSpec {
  std::string method;  // "get", "post"
  std::string path;    // "/v1/devices/{serial}/runs"
};

class HttpApi {
 public:
  HttpApi(Store& store, ApiOptions options);
  ~HttpApi();

  // Registers the hooks and a handler for every method on `server`.
  void Install(httplib::Server& server);

  // The answer to `head` (whose request has no body) from memory alone, with its
  // access-log line and metrics recorded; nullopt when it needs a worker. `remote`
  // is the client's address; `received`, when the head had arrived.
  std::optional<Reply> AnswerFromMemory(const RequestHead& head, std::string_view remote,
                                        std::chrono::steady_clock::time_point received);

  // The answer to a request the server's framing refused (`refusal`, from
  // ParseRequestHead or the body limit), logged and counted once. `head` when its
  // request line was read (the head may stop at the field refused).
  Reply Refusal(const Status& refusal, const RequestHead* head, std::string_view remote,
                std::chrono::steady_clock::time_point received);

  // Around the requests a server answers from memory in one batch on one thread,
  // every one received before BeginBatch: the store's change version is read once
  // for the batch; each request still sees every change committed before it arrived.
  void BeginBatch();
  void EndBatch();

  // The routes, for the OpenAPI test.
  static std::vector<RouteSpec> Routes();

  struct Route;     // a route of the table (the .cc)
  struct Admitted;  // a request routed and authorized

 private:
  // Routes `method target`, reads its query and checks its key at `version`:
  // the admitted request, or the reply that refuses it. With `from_memory`,
  // nullopt when deciding would need the store. `route` is set to the template
  // the path matched (for any method), admitted or refused; "unmatched" when none.
  std::optional<Admitted> Admit(std::string_view method, std::string_view target,
                                const std::vector<HeaderField>& headers,
                                std::optional<std::int64_t> version, bool from_memory,
                                Reply* refusal, std::string_view* route);
  // A cpp-httplib request admitted (once per request: by the Expect hook or the
  // pre-routing hook), or the refusal written to `res`.
  bool AdmitLibraryRequest(const httplib::Request& req, httplib::Response& res);
  void Dispatch(const httplib::Request& req, httplib::Response& res);
  // On every reply: the request id, the trace response, nosniff, Vary, the CORS
  // fields for an allowed Origin, a problem's instance (`path`) and request_id;
  // and for a 500 or 503, its event line in the log.
  void Decorate(Reply& reply, const RequestIds& ids, std::string_view path,
                const std::vector<HeaderField>& fields);
  // The answer to OPTIONS on a known path (`allow`: its methods): 204 with Allow,
  // and what a CORS preflight from an allowed origin asks.
  Reply Options(const std::string& allow, const std::vector<HeaderField>& headers) const;
  bool CorsAllows(std::string_view origin) const;  // ApiOptions::cors_origins
  // One line to the access log's sink.
  void WriteLine(const std::string& line);
  // Metrics and the access-log line of one answered request.
  void Record(const AccessRecord& record, std::chrono::steady_clock::time_point received);

  Store& store_;
  ApiOptions options_;
  Metrics metrics_;
  Lookups lookups_;
  FleetViews fleet_{store_};
  Readiness readiness_;
  Auth auth_;
  ApiContext context_;
  Router router_;
};

}  // namespace imucal
