// The route table, admission (routing, query, key) and the three paths to a handler.
#include "http/http_api.h"

#include <algorithm>
#include <charconv>

#include "domain/rfc3339.h"
#include "http/access_log.h"
#include "http/edge_status.h"
#include "http/log.h"

namespace imucal {

struct HttpApi::Route {
  const char* method;  // "GET" (HEAD too) or "POST"
  const char* path;    // as http/openapi.json writes it
  Handler handler;
  MemoryHandler from_memory;  // nullptr: answered by a worker only
  std::optional<Scope> scope;  // the key needed; nullopt: none
  std::vector<std::string_view> query;  // the query parameters it takes
};

struct HttpApi::Admitted {
  const Route* route = nullptr;
  PathParams params;
  QueryParams query;
  std::string actor;
  std::int64_t version = 0;
};

namespace {

// A handler that never reads the store, as one that answers from memory.
template <Handler handler>
std::optional<Reply> Always(ApiContext& c, const Call& call) {
  return handler(c, call);
}

// The lookup's query: ?format= and what an autopilot's file is for (ExportTarget).
std::vector<std::string_view> LookupQuery() {
  std::vector<std::string_view> known = {"format"};
  known.insert(known.end(), std::begin(kExportTargetFields), std::end(kExportTargetFields));
  return known;
}

// The routes. The lookup fleets poll comes first.
const std::vector<HttpApi::Route>& Table() {
  using namespace routes;
  static const std::vector<HttpApi::Route> table = {
      {"GET", "/v1/devices/{serial}/calibration", CurrentCalibration,
       CurrentCalibrationFromMemory, Scope::kRead, LookupQuery()},
      {"GET", "/livez", Livez, Always<Livez>, std::nullopt, {}},
      {"GET", "/readyz", Readyz, ReadyzFromMemory, std::nullopt, {}},
      {"GET", "/metrics", MetricsText, Always<MetricsText>, std::nullopt, {}},
      {"GET", "/openapi.json", OpenApi, nullptr, std::nullopt, {}},
      {"GET", "/problems/{name}", ProblemTypePage, Always<ProblemTypePage>, std::nullopt, {}},
      {"POST", "/v1/calibrate", Calibrate, nullptr, Scope::kWrite, {}},
      {"GET", "/v1/devices", ListDevices, nullptr, Scope::kRead,
       {"limit", "cursor", "due_before", "status"}},
      {"GET", "/v1/devices/{serial}", GetDevice, nullptr, Scope::kRead, {}},
      {"GET", "/v1/fleet", Fleet, nullptr, Scope::kRead, {}},
      {"POST", Metrics::kUploadRoute, Upload, nullptr, Scope::kWrite, {}},
      {"GET", Metrics::kUploadRoute, ListRuns, nullptr, Scope::kRead, {"limit", "cursor"}},
      {"GET", "/v1/devices/{serial}/runs/{run_id}", GetRun, nullptr, Scope::kRead, {}},
      {"POST", "/v1/devices/{serial}/runs/{run_id}/release", Release, nullptr, Scope::kAdmin, {}},
      {"POST", "/v1/devices/{serial}/runs/{run_id}/reject", Reject, nullptr, Scope::kAdmin, {}},
      {"GET", "/v1/devices/{serial}/drift", Drift, nullptr, Scope::kRead, {}},
      {"GET", "/v1/devices/{serial}/thermal", Thermal, nullptr, Scope::kRead, {}},
      {"GET", "/v1/devices/{serial}/runs/{run_id}/samples", RunSamples, nullptr, Scope::kRead,
       {"file"}},
      {"GET", "/v1/devices/{serial}/runs/{run_id}/certificate", Certificate, nullptr,
       Scope::kRead, {}},
      {"GET", "/v1/devices/{serial}/profile", GetDeviceProfile, nullptr, Scope::kRead, {}},
      {"POST", "/v1/devices/{serial}/profile", AddDeviceProfile, nullptr, Scope::kAdmin, {}},
      {"GET", "/v1/models/{model}/profile", GetModelProfile, nullptr, Scope::kRead, {}},
      {"POST", "/v1/models/{model}/profile", AddModelProfile, nullptr, Scope::kAdmin, {}},
      {"GET", "/", DashboardPage, nullptr, std::nullopt, {}},
      {"GET", "/devices/{serial}", DashboardPage, nullptr, std::nullopt, {}},
      {"GET", "/devices/{serial}/flags", DashboardPage, nullptr, std::nullopt, {}},
      {"GET", "/devices/{serial}/runs/{run_id}", DashboardPage, nullptr, std::nullopt, {}},
      {"GET", "/upload", DashboardPage, nullptr, std::nullopt, {}},
      {"GET", "/web/{file}", WebAsset, nullptr, std::nullopt, {}},
  };
  return table;
}

// What the hooks around one request on cpp-httplib know of it: a worker serves one
// request at a time, from the Expect or pre-routing hook to the logger.
struct LibraryRequest {
  bool started = false;
  std::chrono::steady_clock::time_point received;
  RequestIds ids;
  std::string_view route = "unmatched";
  std::optional<HttpApi::Admitted> admitted;
};
thread_local LibraryRequest t_request;
thread_local std::optional<std::int64_t> t_batch_version;  // BeginBatch's

std::vector<HeaderField> FieldsOf(const httplib::Request& req) {
  std::vector<HeaderField> fields;
  fields.reserve(req.headers.size());
  for (const auto& [name, value] : req.headers) fields.push_back({name, value});
  return fields;
}

std::optional<std::string_view> FindField(const std::vector<HeaderField>& fields,
                                          std::string_view name) {
  for (const HeaderField& f : fields) {
    if (EqualsNoCase(f.name, name)) return f.value;
  }
  return std::nullopt;
}

std::uint64_t DeclaredLength(const std::vector<HeaderField>& fields) {
  std::uint64_t n = 0;
  if (const auto v = FindField(fields, "Content-Length")) std::from_chars(v->data(), v->data() + v->size(), n);
  return n;
}

std::string_view PathOf(std::string_view target) { return target.substr(0, target.find('?')); }

RequestIds IdsOf(const std::vector<HeaderField>& fields) {
  return RequestIds::Of(FindField(fields, "X-Request-Id"), FindField(fields, "traceparent"));
}

// What a browser on an allowed origin may send (CORS preflights) and read.
constexpr const char* kCorsRequestHeaders =
    "Authorization, Content-Type, If-None-Match, X-Request-Id, traceparent";
constexpr const char* kCorsExposedHeaders =
    "ETag, Location, X-Request-Id, Retry-After, Content-Disposition, WWW-Authenticate, Allow, "
    "traceresponse";
constexpr const char* kCorsMaxAge_s = "600";

void ToResponse(const Reply& reply, httplib::Response& res) {
  res.status = reply.status;
  for (const auto& [name, value] : reply.headers) res.set_header(name, value);
  if (!reply.content_type.empty()) res.set_content(reply.body, reply.content_type);
}

}  // namespace

std::optional<std::string_view> Call::Header(std::string_view name) const {
  return FindField(headers, name);
}

double ApiContext::Now() const {
  if (options.now_unix_s) return options.now_unix_s();
  return NowUnixSeconds();
}

HttpApi::HttpApi(Store& store, ApiOptions options)
    : store_(store),
      options_(std::move(options)),
      lookups_(store),
      auth_(store, options_.anonymous_read),
      context_{store_, options_, metrics_, lookups_, readiness_, fleet_} {
  const auto& table = Table();
  for (std::size_t i = 0; i < table.size(); ++i) {
    router_.Add(table[i].method, table[i].path, static_cast<int>(i));
  }
}

HttpApi::~HttpApi() = default;

std::vector<RouteSpec> HttpApi::Routes() {
  std::vector<RouteSpec> specs;
  for (const Route& r : Table()) {
    std::string method = r.method;
    std::transform(method.begin(), method.end(), method.begin(), ::tolower);
    specs.push_back({method, r.path});
  }
  return specs;
}

void HttpApi::BeginBatch() {
  const Result<std::int64_t> version = store_.ChangeVersion();
  t_batch_version = version.ok() ? std::optional(*version) : std::nullopt;
}

void HttpApi::EndBatch() { t_batch_version.reset(); }

std::optional<HttpApi::Admitted> HttpApi::Admit(std::string_view method, std::string_view target,
                                                const std::vector<HeaderField>& headers,
                                                std::optional<std::int64_t> version,
                                                bool from_memory, Reply* refusal,
                                                std::string_view* route_label) {
  const std::size_t q = target.find('?');
  const std::string_view path = target.substr(0, q);
  Router::Match match = router_.Find(method, path);
  *route_label = match.path_template.empty() ? std::string_view("unmatched") : match.path_template;
  if (match.id < 0 && method == "OPTIONS" && !match.allow.empty()) {
    *refusal = Options(match.allow, headers);
    return std::nullopt;
  }
  if (match.id < 0) {
    *refusal = match.allow.empty()
                   ? Problem(Status::NotFound("no such resource: " + std::string(method) + " " +
                                              std::string(path) +
                                              " (the API is described at /openapi.json)"))
                   : Problem(Status::Of(edge::kMethodNotAllowed,
                                        std::string(method) + " is not allowed on " +
                                            std::string(path) + "; it allows " + match.allow))
                         .Header("Allow", match.allow);
    return std::nullopt;
  }
  const Route& route = Table()[static_cast<std::size_t>(match.id)];
  if (from_memory && route.from_memory == nullptr) return std::nullopt;
  Result<QueryParams> query =
      ParseQuery(q == std::string_view::npos ? std::string_view() : target.substr(q + 1), route.query);
  if (!query.ok()) {
    *refusal = Problem(query.status());
    return std::nullopt;
  }
  if (const auto encoding = FindField(headers, "Content-Encoding");
      encoding && !EqualsNoCase(*encoding, "identity")) {
    *refusal = Problem(Status::Of(edge::kUnsupportedMedia,
                                  "Content-Encoding '" + std::string(*encoding) +
                                      "' is not accepted: send the body uncompressed"));
    return std::nullopt;
  }
  if (!version) {
    if (from_memory) return std::nullopt;
    Result<std::int64_t> read = store_.ChangeVersion();
    if (!read.ok()) {
      *refusal = Problem(read.status());
      return std::nullopt;
    }
    version = *read;
  }
  Admitted admitted{&route, std::move(match.params), std::move(query.value()), "", *version};
  if (route.scope) {
    const std::optional<std::string_view> authorization = FindField(headers, "Authorization");
    const bool reads = method == "GET" || method == "HEAD";
    std::optional<Result<std::string>> actor =
        from_memory ? auth_.AuthorizeFromMemory(authorization, *route.scope, reads, *version)
                    : std::optional(auth_.Authorize(authorization, *route.scope, reads, *version));
    if (!actor) return std::nullopt;
    if (!actor->ok()) {
      *refusal = Auth::Refusal(actor->status(), authorization.has_value());
      return std::nullopt;
    }
    admitted.actor = std::move(actor->value());
  }
  return admitted;
}

std::optional<Reply> HttpApi::AnswerFromMemory(const RequestHead& head, std::string_view remote,
                                               std::chrono::steady_clock::time_point received) {
  if (!t_batch_version) return std::nullopt;
  Reply reply;
  std::string_view route;
  std::optional<Admitted> admitted =
      Admit(head.method, head.target, head.fields, t_batch_version, true, &reply, &route);
  if (admitted) {
    const std::vector<FormPart> no_parts;
    const Call call{head.method, admitted->params, admitted->query, head.fields, {},
                    no_parts,    admitted->actor,  admitted->version};
    std::optional<Reply> answer = admitted->route->from_memory(context_, call);
    if (!answer) return std::nullopt;
    reply = std::move(*answer);
  } else if (reply.status == 0) {
    return std::nullopt;
  }
  const RequestIds ids = IdsOf(head.fields);
  Decorate(reply, ids, head.path, head.fields);
  Record({ids, remote, head.method, head.target, route, reply.status, 0, 0, reply.body.size(),
          head.Field("User-Agent").value_or(""), head.Field("Authorization").value_or("")},
         received);
  return reply;
}

Reply HttpApi::Refusal(const Status& refusal, const RequestHead* head, std::string_view remote,
                       std::chrono::steady_clock::time_point received) {
  Reply reply = Problem(refusal);
  static const std::vector<HeaderField> kNoFields;
  const std::vector<HeaderField>& fields = head ? head->fields : kNoFields;
  const RequestIds ids = IdsOf(fields);
  std::string_view route = "unparsed";  // no request line could be read
  if (head) {
    const std::string_view matched = router_.Find(head->method, head->path).path_template;
    route = matched.empty() ? std::string_view("unmatched") : matched;
  }
  Decorate(reply, ids, head ? head->path : "", fields);
  Record({ids, remote, head ? head->method : "", head ? head->target : "", route, reply.status,
          0, head ? head->content_length : 0, reply.body.size(),
          FindField(fields, "User-Agent").value_or(""),
          FindField(fields, "Authorization").value_or("")},
         received);
  return reply;
}

bool HttpApi::CorsAllows(std::string_view origin) const {
  const std::vector<std::string>& allowed = options_.cors_origins;
  return std::find(allowed.begin(), allowed.end(), "*") != allowed.end() ||
         std::find(allowed.begin(), allowed.end(), origin) != allowed.end();
}

Reply HttpApi::Options(const std::string& allow, const std::vector<HeaderField>& headers) const {
  Reply reply{kHttpNoContent, "", "", {}};
  reply.Header("Allow", allow);
  const std::optional<std::string_view> origin = FindField(headers, "Origin");
  if (origin && FindField(headers, "Access-Control-Request-Method") && CorsAllows(*origin)) {
    reply.Header("Access-Control-Allow-Methods", allow);
    reply.Header("Access-Control-Allow-Headers", kCorsRequestHeaders);
    reply.Header("Access-Control-Max-Age", kCorsMaxAge_s);
  }
  return reply;
}

void HttpApi::Decorate(Reply& reply, const RequestIds& ids, std::string_view path,
                       const std::vector<HeaderField>& fields) {
  reply.Header("X-Request-Id", ids.request_id);
  if (!ids.trace_id.empty()) reply.Header("traceresponse", ids.TraceResponse());
  reply.Header("X-Content-Type-Options", "nosniff");
  if (reply.content_type == "application/problem+json" && reply.body.ends_with('}')) {
    reply.body.pop_back();
    if (!path.empty()) reply.body += ",\"instance\":" + Dump(nlohmann::json(std::string(path)));
    reply.body += ",\"request_id\":" + Dump(nlohmann::json(ids.request_id)) + "}";
  }
  if (!options_.cors_origins.empty()) {
    // "*": the same fields on every answer. Named origins: the answer names the
    // one it allows, and so varies on Origin.
    const bool any = CorsAllows("*");
    if (!any) reply.AddVary("Origin");
    const auto origin = FindField(fields, "Origin");
    if (any || (origin && CorsAllows(*origin))) {
      reply.Header("Access-Control-Allow-Origin", any ? "*" : std::string(*origin));
      reply.Header("Access-Control-Expose-Headers", kCorsExposedHeaders);
    }
  }
  if (!reply.cause.empty()) WriteLine(ServerErrorLine(ids, reply.status, reply.cause, context_.Now()));
  // What cpp-httplib gzips for a client that accepts it (its
  // can_compress_content_type): a shared cache must key such answers, and the
  // 304s that stand for them, on Accept-Encoding.
  const std::string_view type = std::string_view(reply.content_type).substr(
      0, reply.content_type.find(';'));
  if (reply.status == kHttpNotModified ||
      (type.starts_with("text/") && type != "text/event-stream") || type == "application/json" ||
      type == "application/javascript" || type == "application/xml" || type == "image/svg+xml") {
    reply.AddVary("Accept-Encoding");
  }
}

void HttpApi::Record(const AccessRecord& record, std::chrono::steady_clock::time_point received) {
  AccessRecord r = record;
  r.duration_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - received).count();
  metrics_.RecordRequest(r.route, r.method, r.status, r.duration_s);
  WriteLine(AccessLogLine(r, context_.Now()));
}

void HttpApi::WriteLine(const std::string& line) {
  if (options_.access_log) {
    options_.access_log(line);
  } else {
    WriteLogLine(line + "\n");
  }
}

bool HttpApi::AdmitLibraryRequest(const httplib::Request& req, httplib::Response& res) {
  if (t_request.started) return t_request.admitted.has_value();
  const std::vector<HeaderField> fields = FieldsOf(req);
  t_request.started = true;
  t_request.received = std::chrono::steady_clock::now();
  t_request.ids = IdsOf(fields);
  Reply refusal;
  t_request.admitted =
      Admit(req.method, req.target, fields, std::nullopt, false, &refusal, &t_request.route);
  if (t_request.admitted) return true;
  Decorate(refusal, t_request.ids, PathOf(req.target), fields);
  ToResponse(refusal, res);
  return false;
}

void HttpApi::Dispatch(const httplib::Request& req, httplib::Response& res) {
  const Admitted& a = *t_request.admitted;
  const std::vector<HeaderField> fields = FieldsOf(req);
  std::vector<FormPart> parts;
  for (const auto& [name, part] : req.files) parts.push_back({name, part.filename, part.content});
  const Call call{req.method, a.params, a.query, fields, req.body, parts, a.actor, a.version};
  Reply reply = a.route->handler(context_, call);
  Decorate(reply, t_request.ids, PathOf(req.target), fields);
  ToResponse(reply, res);
}

void HttpApi::Install(httplib::Server& server) {
  // Before the body is read: a client without a key is never asked for it.
  server.set_expect_100_continue_handler(
      [this](const httplib::Request& req, httplib::Response& res) {
        return AdmitLibraryRequest(req, res) ? kHttpContinue : res.status;
      });
  server.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    return AdmitLibraryRequest(req, res) ? httplib::Server::HandlerResponse::Unhandled
                                         : httplib::Server::HandlerResponse::Handled;
  });
  // Admission routed the request; the library only calls back.
  const auto dispatch = [this](const httplib::Request& req, httplib::Response& res) {
    Dispatch(req, res);
  };
  server.Get(".*", dispatch);
  server.Post(".*", dispatch);
  // Runs after each response is written.
  server.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    LibraryRequest r = std::move(t_request);
    t_request = LibraryRequest{};
    if (!r.started) {  // refused by the library before the hooks (a bad Range, say)
      r.received = std::chrono::steady_clock::now();
      r.route = "unparsed";
    }
    const std::vector<HeaderField> fields = FieldsOf(req);
    if (r.ids.request_id.empty()) r.ids = IdsOf(fields);
    Record({r.ids, req.remote_addr, req.method, req.target, r.route, res.status, 0,
            DeclaredLength(fields), res.body.size(), FindField(fields, "User-Agent").value_or(""),
            FindField(fields, "Authorization").value_or("")},
           r.received);
  });
  // What the library refuses itself (a body that stopped arriving, an unreadable
  // multipart body) gets a problem document too.
  server.set_error_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    const bool timed_out = options_.request_timed_out && options_.request_timed_out();
    const bool stopping = options_.stopping && options_.stopping();
    Reply reply = Problem(
        stopping ? Status::Unavailable("the server is stopping and did not read the whole "
                                       "request: send it again")
        : timed_out ? Status::Of(edge::kTimeout,
                                 "the request's body did not arrive in time (it stalled, or "
                                 "came slower than the server's minimum rate)")
        : res.status >= HttpStatus(StatusCode::kInternal)
            ? Status::Internal("the HTTP library answered " + std::to_string(res.status))
            : Status::Malformed("the request's body could not be read as its Content-Type "
                                "says (a multipart body needs its boundary)"));
    const std::vector<HeaderField> fields = FieldsOf(req);
    if (t_request.ids.request_id.empty()) t_request.ids = IdsOf(fields);
    Decorate(reply, t_request.ids, PathOf(req.target), fields);
    res.headers.clear();
    ToResponse(reply, res);
  });
  server.set_exception_handler(
      [this](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
          std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
        }
        Reply reply = Problem(Status::Internal("exception in a handler: " + what));
        Decorate(reply, t_request.ids, PathOf(req.target), FieldsOf(req));
        ToResponse(reply, res);
      });
  server.set_payload_max_length(options_.max_upload_bytes);
}

}  // namespace imucal
