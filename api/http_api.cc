// Routes of the imucal HTTP API.
#include "api/http_api.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <regex>

#include <nlohmann/json.hpp>

#include "api/calibration_json.h"
#include "api/calibration_request.h"
#include "api/exports.h"
#include "api/keys.h"
#include "api/problem.h"
#include "api/rfc3339.h"
#include "core/outliers.h"
#include "core/run_to_run.h"
#include "core/units.h"
#include "core/xsens_reader.h"
#include "core/text_scan.h"

namespace imucal {
namespace {

using nlohmann::json;

constexpr const char* kRealm = "Bearer realm=\"imucal\"";

// Bodies can hold what clients sent (file names), which need not be UTF-8.
std::string Dump(const json& body) {
  return body.dump(-1, ' ', false, json::error_handler_t::replace);
}

void SendJson(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(Dump(body), "application/json");
}

// 1 to 64 ASCII letters, digits and the characters of `punctuation`.
bool IsToken(const std::string& s, std::string_view punctuation) {
  return !s.empty() && s.size() <= 64 && std::all_of(s.begin(), s.end(), [&](char c) {
    return (c >= '0' && c <= '9') || (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
           punctuation.find(c) != std::string_view::npos;
  });
}

// The serial in the path, or nullopt after a 400.
std::optional<std::string> Serial(const httplib::Request& req, httplib::Response& res) {
  const std::string serial = req.matches[1];
  if (!IsToken(serial, "._-")) {
    SetProblem(res, 400, "device serial " + text::Quote(serial) +
                             " is not valid: use 1 to 64 letters, digits, '.', '_' or '-'");
    return std::nullopt;
  }
  return serial;
}

std::optional<std::int64_t> RunId(const std::string& text) {
  double v;
  if (text.empty() || text.size() > 18 || text.find_first_not_of("0123456789") != std::string::npos ||
      !text::ParseDouble(text, &v)) {
    return std::nullopt;
  }
  return static_cast<std::int64_t>(v);
}

json RunJson(const StoredRun& run, bool with_positions) {
  json j = json::parse(run.calibration_json);
  if (!with_positions) j.erase("positions");
  j["run_id"] = std::to_string(run.run_id);
  j["device"] = run.device;
  j["kind"] = run.kind;
  j["recorded_at"] = FormatRfc3339(run.recorded_at_unix_s);
  j["uploaded_at"] = FormatRfc3339(run.uploaded_at_unix_s);
  j["status"] = run.accepted ? "accepted" : "rejected";
  j["reject_reason"] = run.reject_reason ? json(*run.reject_reason) : json(nullptr);
  j["released"] = run.released;
  j["content_sha256"] = run.content_sha256;
  j["operator"] = run.operator_name;
  j["rig"] = run.rig;
  j["notes"] = run.notes;
  j["inputs"] = json::parse(run.inputs_json);
  return j;
}

// released_run_id is the six-position run's (the one the accelerometer comes from);
// released_runs holds every kind's.
json DeviceJson(const DeviceRecord& d) {
  json released = json::object();
  for (const auto& [kind, run_id] : d.released_runs) released[kind] = std::to_string(run_id);
  return {{"serial", d.serial},
          {"created_at", FormatRfc3339(d.created_at_unix_s)},
          {"runs", d.runs},
          {"released_run_id", released.value("six_position", json(nullptr))},
          {"released_runs", released},
          {"latest_run", d.latest ? RunJson(*d.latest, false) : json(nullptr)}};
}

std::string RunPath(const StoredRun& run) {
  return "/v1/devices/" + run.device + "/runs/" + std::to_string(run.run_id);
}

std::string EncodeCursor(const StoredRun& run) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%lld:%.17g", static_cast<long long>(run.run_id),
                run.recorded_at_unix_s);
  return buf;
}

// `limit` and `cursor` query parameters; nullopt after a 400.
struct PageRequest {
  int limit = 20;
  std::optional<std::string> cursor;
};
std::optional<PageRequest> Page(const httplib::Request& req, httplib::Response& res,
                                int max_limit) {
  PageRequest page;
  if (req.has_param("limit")) {
    const std::string v = req.get_param_value("limit");
    double limit;
    if (!text::ParseDouble(v, &limit) || limit != std::floor(limit) || limit < 1 ||
        limit > max_limit) {
      SetProblem(res, 400, "query parameter limit: " + text::Quote(v) +
                               " must be a whole number from 1 to " + std::to_string(max_limit));
      return std::nullopt;
    }
    page.limit = static_cast<int>(limit);
  }
  if (req.has_param("cursor")) page.cursor = req.get_param_value("cursor");
  return page;
}

std::optional<RunCursor> DecodeRunCursor(const std::string& text) {
  const std::size_t colon = text.find(':');
  if (colon == std::string::npos) return std::nullopt;
  const std::optional<std::int64_t> id = RunId(text.substr(0, colon));
  double t;
  if (!id || !text::ParseDouble(text.substr(colon + 1), &t)) return std::nullopt;
  return RunCursor{t, *id};
}

bool ContentTypeIs(const httplib::Request& req, const char* type) {
  const std::string value = req.get_header_value("Content-Type");
  return value.compare(0, std::strlen(type), type) == 0 &&
         (value.size() == std::strlen(type) || value[std::strlen(type)] == ';' ||
          value[std::strlen(type)] == ' ');
}

// The request's calibration inputs, or nullopt after a 415 or 400.
std::optional<CalibrationRequest> ParseCalibrationRequest(const httplib::Request& req,
                                                          httplib::Response& res) {
  const bool multipart = ContentTypeIs(req, "multipart/form-data");
  if (!multipart && !ContentTypeIs(req, "application/json")) {
    SetProblem(res, 415, "Content-Type " + text::Quote(req.get_header_value("Content-Type")) +
                             " is not accepted: send the recordings as multipart/form-data, or "
                             "pose summaries as application/json");
    return std::nullopt;
  }
  Result<CalibrationRequest> parsed =
      multipart ? ParseMultipartRequest(req.files) : ParseJsonRequest(req.body);
  if (!parsed.ok()) {
    SetProblem(res, 400, parsed.status().message());
    return std::nullopt;
  }
  return std::move(parsed.value());
}

// Whether an If-None-Match header matches `etag` (weak comparison, RFC 9110 §13.1.2).
bool NoneMatch(const std::string& header, const std::string& etag) {
  if (header.empty()) return false;
  std::size_t pos = 0;
  while (pos < header.size()) {
    std::size_t end = header.find(',', pos);
    if (end == std::string::npos) end = header.size();
    std::string tag(text::Trim(std::string_view(header).substr(pos, end - pos)));
    if (tag == "*") return true;
    if (tag.compare(0, 2, "W/") == 0) tag.erase(0, 2);
    if (tag == etag) return true;
    pos = end + 1;
  }
  return false;
}

// What the hooks around a request know of it. A worker thread serves one request
// at a time, from the pre-routing hook to the logger.
struct RequestContext {
  bool started = false;
  std::chrono::steady_clock::time_point start;
  const char* route = "unmatched";
  std::string id;
  std::optional<std::int64_t> change_version;  // the store's, read once per request
};
thread_local RequestContext t_request;
thread_local std::optional<std::int64_t> t_batch_change_version;  // BeginBatch's

// The client's X-Request-Id when it is a plain token, else a new random one.
std::string RequestId(const httplib::Request& req) {
  const std::string given = req.get_header_value("X-Request-Id");
  if (IsToken(given, "._:-")) return given;
  thread_local std::mt19937_64 rng(std::random_device{}());
  std::uint64_t bits = rng();
  std::string id(16, '0');
  for (int i = 15; i >= 0; --i, bits >>= 4) id[i] = "0123456789abcdef"[bits & 15];
  return id;
}

// Requests refused on their headers alone, before the body is read: cpp-httplib
// 0.11.4 checks the body limit neither on chunked bodies nor on inflated ones
// (notes/cpp-httplib-0.11.md), so neither is accepted.
struct Refusal {
  int status;
  std::string detail;
};
std::optional<Refusal> RefuseBeforeBody(const httplib::Request& req) {
  // 0.11.4 has no limit on the number of headers either (CVE-2025-52887); past
  // this many, the request is refused (the library adds REMOTE_ADDR and REMOTE_PORT).
  constexpr std::size_t kMaxHeaders = 100;
  if (req.headers.size() > kMaxHeaders) {
    return Refusal{431, "the request has " + std::to_string(req.headers.size()) +
                            " header fields; at most " + std::to_string(kMaxHeaders) +
                            " are accepted"};
  }
  if (req.has_header("Transfer-Encoding")) {
    return Refusal{411, "send the body with a Content-Length; Transfer-Encoding (chunked) is "
                        "not accepted"};
  }
  if (req.has_header("Content-Encoding") && req.get_header_value("Content-Encoding") != "identity") {
    return Refusal{415, "Content-Encoding " + text::Quote(req.get_header_value("Content-Encoding")) +
                            " is not accepted: send the body uncompressed"};
  }
  return std::nullopt;
}

}  // namespace

HttpApi::HttpApi(Store& store, ApiOptions options) : store_(store), options_(std::move(options)) {}

double HttpApi::Now() const {
  if (options_.now_unix_s) return options_.now_unix_s();
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

const std::vector<HttpApi::Route>& HttpApi::RouteTable() {
  // The library tries the routes of a method in this order: the lookup fleets
  // poll comes first.
  static const std::vector<Route> routes = {
      {"get", "/v1/devices/{serial}/calibration", &HttpApi::CurrentCalibration},
      {"get", "/livez", &HttpApi::Livez},
      {"get", "/metrics", &HttpApi::MetricsText},
      {"get", "/readyz", &HttpApi::Readyz},
      {"get", "/openapi.json", &HttpApi::OpenApi},
      {"post", "/v1/calibrate", &HttpApi::Calibrate},
      {"get", "/v1/devices", &HttpApi::ListDevices},
      {"get", "/v1/devices/{serial}", &HttpApi::GetDevice},
      {"post", "/v1/devices/{serial}/runs", &HttpApi::Upload},
      {"get", "/v1/devices/{serial}/runs", &HttpApi::ListRuns},
      {"get", "/v1/devices/{serial}/runs/{run_id}", &HttpApi::GetRun},
      {"post", "/v1/devices/{serial}/runs/{run_id}/release", &HttpApi::Release},
      {"post", "/v1/devices/{serial}/runs/{run_id}/reject", &HttpApi::Reject},
      {"get", "/v1/devices/{serial}/drift", &HttpApi::Drift},
      {"get", "/v1/devices/{serial}/runs/{run_id}/samples", &HttpApi::RunSamples},
      {"get", "/", &HttpApi::DashboardPage},
      {"get", "/devices/{serial}", &HttpApi::DashboardPage},
      {"get", "/devices/{serial}/runs/{run_id}", &HttpApi::DashboardPage},
      {"get", "/upload", &HttpApi::DashboardPage},
      {"get", "/web/{file}", &HttpApi::WebAsset},
  };
  return routes;
}

std::vector<RouteSpec> HttpApi::Routes() {
  std::vector<RouteSpec> specs;
  for (const Route& r : RouteTable()) specs.push_back({r.method, r.path});
  return specs;
}

bool HttpApi::IsQuick(std::string_view method, std::string_view path) {
  if (method != "GET") return false;
  if (path == "/livez" || path == "/readyz" || path == "/metrics") return true;
  constexpr std::string_view kDevices = "/v1/devices/", kLookup = "/calibration";
  if (!path.starts_with(kDevices) || !path.ends_with(kLookup)) return false;
  const std::string_view serial =
      path.substr(kDevices.size(), path.size() - kDevices.size() - kLookup.size());
  return !serial.empty() && serial.find('/') == std::string_view::npos;
}

void HttpApi::Install(httplib::Server* server) {
  for (const Route& route : RouteTable()) {
    // "{name}" becomes one path segment; the handlers validate what it holds.
    const std::string pattern = std::regex_replace(route.path, std::regex("\\{[a-z_]+\\}"),
                                                   "([^/]+)");
    const Handler handler = route.handler;
    const char* path = route.path;
    auto call = [this, handler, path](const httplib::Request& req, httplib::Response& res) {
      t_request.route = path;
      (this->*handler)(req, res);
    };
    if (std::string(route.method) == "get") {
      server->Get(pattern, call);
    } else {
      server->Post(pattern, call);
    }
  }
  // Refused on their headers (chunked or compressed bodies, too many headers): the
  // answer says "Connection: close", and the server ends the connection after it,
  // reading and dropping what the client still sends (EventServer), so that no byte
  // of that body is ever taken for a request.
  server->set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
    t_request =
        RequestContext{true, std::chrono::steady_clock::now(), "unmatched", RequestId(req), {}};
    res.set_header("X-Request-Id", t_request.id);
    const std::optional<Refusal> refusal = RefuseBeforeBody(req);
    if (!refusal) return httplib::Server::HandlerResponse::Unhandled;
    SetProblem(res, refusal->status, refusal->detail);
    res.set_header("Connection", "close");
    return httplib::Server::HandlerResponse::Handled;
  });
  // Runs after each response is written.
  server->set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    AfterResponse(req, res);
  });
  server->set_payload_max_length(options_.max_upload_bytes);
  const std::size_t limit_mb = options_.max_upload_bytes >> 20;
  server->set_error_handler([limit_mb](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 404) {
      SetProblem(res, 404, "no such resource: " + req.method + " " + req.path +
                               " (the API is described at /openapi.json)");
    } else if (res.status == 413) {
      SetProblem(res, 413, "the request body is larger than the limit of " +
                               std::to_string(limit_mb) + " MB (imucald --max-upload-mb)");
    } else {
      SetProblem(res, res.status, std::string(StatusTitle(res.status)) + ": the request could "
                                  "not be read");
    }
  });
  server->set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string what = "unknown exception";
        try {
          std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          what = e.what();
        } catch (...) {
        }
        SetProblem(res, Status::Internal("exception in a handler: " + what));
      });
}

std::optional<std::string> HttpApi::Authorize(const httplib::Request& req, httplib::Response& res,
                                              Scope needed) {
  const std::string header = req.get_header_value("Authorization");
  if (header.empty()) {
    if (needed == Scope::kRead && options_.anonymous_read) return "anonymous";
    res.set_header("WWW-Authenticate", kRealm);
    SetProblem(res, 401, "this request needs an API key with scope " + std::string(Name(needed)) +
                             ": send Authorization: Bearer <key>");
    return std::nullopt;
  }
  const auto invalid = [&](const std::string& why) {
    res.set_header("WWW-Authenticate", std::string(kRealm) + ", error=\"invalid_token\"");
    SetProblem(res, 401, why);
    return std::nullopt;
  };
  if (header.compare(0, 7, "Bearer ") != 0) {
    return invalid("the Authorization header must be 'Bearer <key>'");
  }
  const std::optional<KeyToken> token = ParseKeyToken(text::Trim(header.substr(7)));
  if (!token) return invalid("the API key is malformed (keys look like imk_<id>_<secret>)");
  Result<std::optional<ApiKey>> key = FindKey(token->key_id);
  if (!key.ok()) {
    SetProblem(res, key.status());
    return std::nullopt;
  }
  if (!*key || (*key)->revoked_at_unix_s || !SecretMatches(**key, token->secret)) {
    return invalid("the API key is not valid: unknown, revoked, or mistyped");
  }
  if (static_cast<int>((*key)->scope) < static_cast<int>(needed)) {
    SetProblem(res, 403, "key " + (*key)->key_id + " has scope " +
                             std::string(Name((*key)->scope)) + "; this request needs " +
                             std::string(Name(needed)));
    return std::nullopt;
  }
  return (*key)->key_id;
}

void HttpApi::AfterResponse(const httplib::Request& req, const httplib::Response& res) {
  // A request the library refused before routing (a malformed request line, say)
  // reaches here without the pre-routing hook.
  const RequestContext r = t_request.started ? std::move(t_request) : RequestContext{};
  t_request = RequestContext{};
  const double seconds =
      r.started ? std::chrono::duration<double>(std::chrono::steady_clock::now() - r.start).count()
                : 0;
  const char* route = r.started ? r.route : "unparsed";
  metrics_.RecordRequest(route, req.method, res.status, seconds);
  if (!options_.access_log) return;
  // Formatted by hand: a JSON object per request would cost more than the lookup.
  // Only the method and path come from the client; they are escaped.
  const auto quoted = [](std::string& out, const std::string& v) {
    const bool plain = std::all_of(v.begin(), v.end(), [](char ch) {
      return ch >= 0x20 && ch < 0x7f && ch != '"' && ch != '\\';
    });
    if (plain) {
      out += '"';
      out += v;
      out += '"';
    } else {
      out += Dump(json(v));
    }
  };
  const auto number = [](std::string& out, auto value, auto... format) {
    char digits[32];
    out.append(digits, std::to_chars(digits, digits + sizeof digits, value, format...).ptr);
  };
  // The time changes once a second: formatted then, not per request.
  thread_local long long t_second = -1;
  thread_local std::string t_time;
  const double now = Now();
  if (static_cast<long long>(now) != t_second) {
    t_second = static_cast<long long>(now);
    t_time = FormatRfc3339(now);
  }
  std::string line;
  line.reserve(256 + req.path.size());
  line += "{\"time\":\"";
  line += t_time;
  line += "\",\"request_id\":\"";
  line += r.id;
  line += "\",\"remote\":\"";
  line += req.remote_addr;
  line += "\",\"method\":";
  quoted(line, req.method);
  line += ",\"path\":";
  quoted(line, req.path);
  line += ",\"route\":\"";
  line += route;
  line += "\",\"status\":";
  number(line, res.status);
  line += ",\"duration_ms\":";
  number(line, seconds * 1e3, std::chars_format::fixed, 3);
  line += ",\"bytes_in\":";
  number(line, req.body.size());
  line += ",\"bytes_out\":";
  number(line, res.body.size());
  line += '}';
  options_.access_log(line);
}

void HttpApi::MetricsText(const httplib::Request&, httplib::Response& res) {
  const ServerGauges server = options_.server_gauges ? options_.server_gauges() : ServerGauges{};
  res.set_content(metrics_.Render(store_.BusyWaits(), server), "text/plain; version=0.0.4");
}

void HttpApi::Livez(const httplib::Request&, httplib::Response& res) {
  SendJson(res, 200, {{"status", "alive"}});
}

void HttpApi::Readyz(const httplib::Request&, httplib::Response& res) {
  const Status ready = store_.CheckReady();
  if (!ready.ok()) {
    SetProblem(res, 503, "not ready: the database is not usable (the server's log has why)");
    std::fprintf(stderr, "imucald: not ready: %s\n", ready.message().c_str());
    return;
  }
  SendJson(res, 200, {{"status", "ready"}});
}

void HttpApi::OpenApi(const httplib::Request&, httplib::Response& res) {
  res.set_content(options_.openapi_json, "application/json");
}

// The dashboard is one page; its script reads the address to show a view. No key
// is needed for the page itself: it asks for one and calls the API with it.
void HttpApi::DashboardPage(const httplib::Request&, httplib::Response& res) {
  const auto page = options_.web_files.find("index.html");
  if (page == options_.web_files.end()) {
    return SetProblem(res, 404, "this imucald was built without the dashboard (web/)");
  }
  res.set_header("Content-Security-Policy",
                 "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_content(page->second, "text/html; charset=utf-8");
}

void HttpApi::WebAsset(const httplib::Request& req, httplib::Response& res) {
  const std::string name = req.matches[1];
  const auto file = options_.web_files.find(name);
  if (file == options_.web_files.end() || name == "index.html") {
    return SetProblem(res, 404, "no dashboard file " + text::Quote(name));
  }
  const auto ends = [&](const char* ext) {
    return name.size() > std::strlen(ext) &&
           name.compare(name.size() - std::strlen(ext), std::string::npos, ext) == 0;
  };
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Cache-Control", "no-cache");
  res.set_content(file->second, ends(".js")    ? "text/javascript; charset=utf-8"
                                : ends(".css") ? "text/css; charset=utf-8"
                                               : "text/plain; charset=utf-8");
}

// A run's uploaded recording, each channel before and after the seed's outlier
// filter (the report's Figure 1), at most kMaxPoints samples per channel.
void HttpApi::RunSamples(const httplib::Request& req, httplib::Response& res) {
  const std::optional<StoredRun> run = ReadableRun(req, res);
  if (!run) return;
  const std::string id_text = std::to_string(run->run_id);
  if (!req.has_param("file")) {
    return SetProblem(res, 400, "query parameter file is missing: give one of the run's "
                                "recordings (inputs.files[].name)");
  }
  const std::string file = req.get_param_value("file");
  if (run->kind == "multi_position") {
    return SetProblem(res, 422, "samples are shown for Xsens recordings; run " + id_text +
                                " is a multi-position run of 't x y z' files");
  }
  Result<std::optional<std::string>> content =
      store_.RawFileContent(run->device, run->run_id, file);
  if (!content.ok()) return SetProblem(res, content.status());
  if (!*content) {
    return SetProblem(res, 404, "run " + id_text + " has no recording " + text::Quote(file));
  }
  const json options = json::parse(run->inputs_json)["options"];
  InputUnits units;
  // The units the run was computed with (stored, so valid).
  if (Result<AccelUnit> a = ParseAccelUnit(options.value("accel_unit", "m/s2")); a.ok()) {
    units.accel = *a;
  }
  if (Result<GyroUnit> g = ParseGyroUnit(options.value("gyro_unit", "rad/s")); g.ok()) {
    units.gyro = *g;
  }
  const double threshold = options.value("outlier_threshold", 2.5);
  Result<Recording> recording = ReadXsensText(**content, file, units);
  if (!recording.ok()) return SetProblem(res, Status::Internal(recording.status().message()));
  constexpr std::size_t kMaxPoints = 20000;
  const std::size_t n = recording->size();
  const std::size_t stride = (n + kMaxPoints - 1) / kMaxPoints;
  json channels = json::object();
  for (int c = 0; c < kChannelCount; ++c) {
    std::vector<std::uint8_t> kept;
    double mean = 0;
    const std::size_t dropped = ZScoreFilter(recording->channels[c], threshold, &kept, &mean);
    json values = json::array(), keep = json::array();
    for (std::size_t i = 0; i < n; i += stride) {
      const double v = recording->channels[c][i];
      values.push_back(std::isfinite(v) ? json(v) : json(nullptr));
      keep.push_back(kept[i] != 0);
    }
    channels[kChannelNames[c]] = {{"unit", c < 3 ? "m/s2" : "rad/s"}, {"outliers", dropped},
                                  {"mean", mean},  {"values", values},
                                  {"kept", keep}};
  }
  SendJson(res, 200, {{"run_id", id_text}, {"file", file}, {"samples", n}, {"stride", stride},
                      {"threshold", threshold}, {"channels", channels}});
}

std::optional<ComputedCalibration> HttpApi::ParseAndCompute(const httplib::Request& req,
                                                            httplib::Response& res,
                                                            CalibrationRequest* request) {
  std::optional<CalibrationRequest> parsed = ParseCalibrationRequest(req, res);
  if (!parsed) return std::nullopt;
  *request = std::move(*parsed);
  Result<ComputedCalibration> computed = Compute(*request);
  if (!computed.ok()) {
    metrics_.RecordCalibrationFailure();
    SetProblem(res, computed.status());
    return std::nullopt;
  }
  return std::move(computed.value());
}

void HttpApi::Calibrate(const httplib::Request& req, httplib::Response& res) {
  if (!Authorize(req, res, Scope::kRead)) return;
  CalibrationRequest request;
  const std::optional<ComputedCalibration> computed = ParseAndCompute(req, res, &request);
  if (!computed) return;
  json body = computed->document;
  body["content_sha256"] = computed->content_sha256;
  body["inputs"] = computed->inputs;
  SendJson(res, 200, body);
}

void HttpApi::Upload(const httplib::Request& req, httplib::Response& res) {
  const std::optional<std::string> actor = Authorize(req, res, Scope::kWrite);
  if (!actor) return;
  const std::optional<std::string> serial = Serial(req, res);
  if (!serial) return;
  CalibrationRequest request;
  const std::optional<ComputedCalibration> computed = ParseAndCompute(req, res, &request);
  if (!computed) return;
  if (!computed->device_id.empty() && computed->device_id != *serial) {
    return SetProblem(res, 422, "the recordings' DeviceId " + computed->device_id +
                                    " is not the device in the path, " + *serial +
                                    ": upload them to /v1/devices/" + computed->device_id +
                                    "/runs, or check the files");
  }
  const double now = Now();
  NewRun run;
  run.device = *serial;
  run.kind = request.kind;
  run.mode = computed->document.value("mode", "standard");
  run.content_sha256 = computed->content_sha256;
  run.recorded_at_unix_s = request.recorded_at_unix_s.value_or(now);
  run.uploaded_at_unix_s = now;
  run.operator_name = request.operator_name;
  run.rig = request.rig;
  run.notes = request.notes;
  run.inputs_json = Dump(computed->inputs);
  run.calibration_json = Dump(computed->document);
  if (request.kind == "six_position") {
    for (std::size_t i = 0; i < computed->document["positions"].size(); ++i) {
      const json& p = computed->document["positions"][i];
      run.positions.push_back({static_cast<int>(i), p["file"], p["orientation"],
                               p["samples"].get<std::int64_t>(), Dump(p)});
    }
  }
  run.raw_files = std::move(request.files);
  run.actor = *actor;
  Result<Store::Inserted> inserted = store_.InsertRun(run);
  if (!inserted.ok()) return SetProblem(res, inserted.status());
  metrics_.RecordUpload(inserted->created);
  res.set_header("Location", RunPath(inserted->run));
  SendJson(res, inserted->created ? 201 : 200, RunJson(inserted->run, true));
}

void HttpApi::ListDevices(const httplib::Request& req, httplib::Response& res) {
  if (!Authorize(req, res, Scope::kRead)) return;
  const std::optional<PageRequest> page = Page(req, res, options_.max_page_size);
  if (!page) return;
  Result<std::vector<DeviceRecord>> devices = store_.ListDevices(page->limit, page->cursor);
  if (!devices.ok()) return SetProblem(res, devices.status());
  json list = json::array();
  for (const DeviceRecord& d : *devices) {
    list.push_back(DeviceJson(d));
  }
  const bool full = static_cast<int>(devices->size()) == page->limit;
  SendJson(res, 200, {{"devices", list},
                      {"next_cursor", full ? json(devices->back().serial) : json(nullptr)}});
}

void HttpApi::GetDevice(const httplib::Request& req, httplib::Response& res) {
  if (!Authorize(req, res, Scope::kRead)) return;
  const std::optional<std::string> serial = Serial(req, res);
  if (!serial) return;
  Result<std::optional<DeviceRecord>> d = store_.GetDevice(*serial);
  if (!d.ok()) return SetProblem(res, d.status());
  if (!*d) return SetProblem(res, 404, "no device " + *serial + " (it has no uploaded run)");
  SendJson(res, 200, DeviceJson(**d));
}

void HttpApi::ListRuns(const httplib::Request& req, httplib::Response& res) {
  if (!Authorize(req, res, Scope::kRead)) return;
  const std::optional<std::string> serial = Serial(req, res);
  if (!serial) return;
  const std::optional<PageRequest> page = Page(req, res, options_.max_page_size);
  if (!page) return;
  std::optional<RunCursor> cursor;
  if (page->cursor) {
    cursor = DecodeRunCursor(*page->cursor);
    if (!cursor) {
      return SetProblem(res, 400, "query parameter cursor: " + text::Quote(*page->cursor) +
                                      " is not a cursor this server returned");
    }
  }
  Result<std::vector<StoredRun>> runs = store_.ListRuns(*serial, page->limit, cursor);
  if (!runs.ok()) return SetProblem(res, runs.status());
  json list = json::array();
  for (const StoredRun& r : *runs) list.push_back(RunJson(r, false));
  const bool full = static_cast<int>(runs->size()) == page->limit;
  SendJson(res, 200, {{"device", *serial},
                      {"runs", list},
                      {"next_cursor", full ? json(EncodeCursor(runs->back())) : json(nullptr)}});
}

std::optional<StoredRun> HttpApi::ReadableRun(const httplib::Request& req,
                                              httplib::Response& res) {
  if (!Authorize(req, res, Scope::kRead)) return std::nullopt;
  const std::optional<std::string> serial = Serial(req, res);
  if (!serial) return std::nullopt;
  const std::string id_text = req.matches[2];
  const std::optional<std::int64_t> id = RunId(id_text);
  Result<std::optional<StoredRun>> run =
      id ? store_.GetRun(*serial, *id) : Result<std::optional<StoredRun>>(std::nullopt);
  if (!run.ok()) {
    SetProblem(res, run.status());
    return std::nullopt;
  }
  if (!*run) SetProblem(res, 404, "device " + *serial + " has no run " + text::Quote(id_text));
  return std::move(run.value());
}

void HttpApi::GetRun(const httplib::Request& req, httplib::Response& res) {
  const std::optional<StoredRun> run = ReadableRun(req, res);
  if (run) SendJson(res, 200, RunJson(*run, true));
}

void HttpApi::CurrentCalibration(const httplib::Request& req, httplib::Response& res) {
  if (!Authorize(req, res, Scope::kRead)) return;
  const std::optional<std::string> serial = Serial(req, res);
  if (!serial) return;
  const std::string format_name = req.has_param("format") ? req.get_param_value("format") : "json";
  const Result<ExportFormat> format = ParseExportFormat(format_name);
  if (!format.ok()) return SetProblem(res, 400, "query parameter " + format.status().message());
  const Result<std::int64_t> version = ChangeVersion();
  if (!version.ok()) return SetProblem(res, version.status());
  const std::string key = *serial + "\n" + format_name;
  std::shared_ptr<const Lookup> lookup = lookups_.Get(*version, key).value_or(nullptr);
  if (!lookup) {
    Result<std::optional<Lookup>> built = BuildLookup(*serial, *format);
    if (!built.ok()) return SetProblem(res, built.status());
    if (!*built) {
      return SetProblem(res, 404, "device " + *serial + " has no accepted six-position or "
                                  "multi-position run to serve");
    }
    lookup = std::make_shared<const Lookup>(std::move(**built));
    lookups_.Put(*version, key, lookup);
  }
  res.set_header("ETag", lookup->etag);
  res.set_header("Cache-Control", "no-cache");
  if (NoneMatch(req.get_header_value("If-None-Match"), lookup->etag)) {
    res.status = 304;
    return;
  }
  res.status = 200;
  res.set_content(lookup->body, lookup->content_type);
}

Result<std::optional<HttpApi::Lookup>> HttpApi::BuildLookup(const std::string& serial,
                                                           ExportFormat format) {
  if (format == ExportFormat::kCsv) {
    // The whole history, newest first, page by page.
    std::vector<StoredRun> runs;
    std::optional<RunCursor> cursor;
    for (;;) {
      Result<std::vector<StoredRun>> page = store_.ListRuns(serial, 1000, cursor);
      if (!page.ok()) return page.status();
      if (page->empty()) break;
      cursor = RunCursor{page->back().recorded_at_unix_s, page->back().run_id};
      runs.insert(runs.end(), page->begin(), page->end());
    }
    if (runs.empty()) return std::optional<Lookup>();
    return std::optional<Lookup>(Tagged(HistoryCsv(runs), "text/csv; charset=utf-8"));
  }
  // The accelerometer from the six-position or multi-position run; the gyroscope
  // from the rate-table run when there is one (its scale factor and misalignment
  // are observable), else from that same run; the noise figures from the Allan run.
  std::optional<StoredRun> current[4];
  const char* kinds[4] = {"six_position", "multi_position", "rate_table", "allan"};
  for (int k = 0; k < 4; ++k) {
    Result<std::optional<StoredRun>> run = store_.CurrentRun(serial, kinds[k]);
    if (!run.ok()) return run.status();
    current[k] = std::move(run.value());
  }
  // The accelerometer from the six-position or the multi-position run: a released
  // one first, then the more recent.
  const auto preferred = [](const std::optional<StoredRun>& a, const std::optional<StoredRun>& b) {
    if (!a || !b) return a ? &*a : b ? &*b : nullptr;
    if (a->released != b->released) return a->released ? &*a : &*b;
    return a->recorded_at_unix_s >= b->recorded_at_unix_s ? &*a : &*b;
  };
  const StoredRun* accel_run = preferred(current[0], current[1]);
  if (!accel_run) return std::optional<Lookup>();
  const auto source = [](const StoredRun& r) {
    return json{{"run_id", std::to_string(r.run_id)},
                {"kind", r.kind},
                {"source", r.released ? "released" : "latest_accepted"},
                {"recorded_at", FormatRfc3339(r.recorded_at_unix_s)}};
  };
  const json doc = json::parse(accel_run->calibration_json);
  const json& a = doc["accelerometer"];
  json gyro = doc["gyroscope"];
  const StoredRun* gyro_run = accel_run;
  if (current[2]) {
    const json table = json::parse(current[2]->calibration_json);
    if (table["gyroscope"].is_object()) {
      gyro = table["gyroscope"];
      gyro_run = &*current[2];
    }
  }
  json body = {
      {"device", serial},
      {"run_id", std::to_string(accel_run->run_id)},
      {"source", accel_run->released ? "released" : "latest_accepted"},
      {"recorded_at", FormatRfc3339(accel_run->recorded_at_unix_s)},
      {"mode", doc["mode"]},
      {"gravity_m_s2", doc["gravity_m_s2"]},
      {"accelerometer",
       {{"unit", a.value("unit", "m/s2")}, {"bias", a["bias"]}, {"scale_factor", a["scale_factor"]},
        {"misalignment", a["misalignment"]}, {"correction", a["correction"]}}},
      {"gyroscope",
       {{"unit", gyro.value("unit", "rad/s")}, {"bias", gyro["bias"]},
        {"scale_factor", gyro["scale_factor"]},
        {"scale_factor_observable", gyro["scale_factor_observable"]},
        {"misalignment", gyro.value("misalignment", json(nullptr))},
        {"correction", gyro["correction"]}}},
      {"noise", nullptr},
      {"sources", {{"accelerometer", source(*accel_run)}, {"gyroscope", source(*gyro_run)}}},
  };
  if (current[3]) {
    body["noise"] = NoiseSummary(json::parse(current[3]->calibration_json));
    body["sources"]["noise"] = source(*current[3]);
  }
  if (format == ExportFormat::kJson) {
    return std::optional<Lookup>(Tagged(Dump(body), "application/json"));
  }
  Result<Exported> exported = ExportLookup(body, format);
  if (!exported.ok()) return exported.status();
  return std::optional<Lookup>(Tagged(exported->body, exported->content_type));
}

HttpApi::Lookup HttpApi::Tagged(std::string body, std::string content_type) {
  Lookup lookup{std::move(body), "", std::move(content_type)};
  lookup.etag = "\"" + Sha256Hex(lookup.body).substr(0, 32) + "\"";
  return lookup;
}

void HttpApi::BeginBatch() {
  const Result<std::int64_t> version = store_.ChangeVersion();
  t_batch_change_version = version.ok() ? std::optional(*version) : std::nullopt;
}

void HttpApi::EndBatch() { t_batch_change_version.reset(); }

Result<std::int64_t> HttpApi::ChangeVersion() {
  if (!t_request.change_version) t_request.change_version = t_batch_change_version;
  if (t_request.change_version) return *t_request.change_version;
  Result<std::int64_t> version = store_.ChangeVersion();
  if (version.ok()) t_request.change_version = *version;
  return version;
}

Result<std::optional<ApiKey>> HttpApi::FindKey(const std::string& key_id) {
  const Result<std::int64_t> version = ChangeVersion();
  if (!version.ok()) return version.status();
  if (std::optional<ApiKey> cached = keys_.Get(*version, key_id)) {
    return std::optional<ApiKey>(std::move(cached));
  }
  Result<std::optional<ApiKey>> key = store_.FindKey(key_id);
  if (key.ok() && *key) keys_.Put(*version, key_id, **key);
  return key;
}

std::optional<HttpApi::RunTarget> HttpApi::AdminTarget(const httplib::Request& req,
                                                       httplib::Response& res) {
  const std::optional<std::string> actor = Authorize(req, res, Scope::kAdmin);
  if (!actor) return std::nullopt;
  const std::optional<std::string> serial = Serial(req, res);
  if (!serial) return std::nullopt;
  const std::string id_text = req.matches[2];
  const std::optional<std::int64_t> id = RunId(id_text);
  if (!id) {
    SetProblem(res, 404, "device " + *serial + " has no run " + text::Quote(id_text));
    return std::nullopt;
  }
  return RunTarget{*actor, *serial, *id};
}

void HttpApi::SendRun(const RunTarget& target, httplib::Response& res) {
  Result<std::optional<StoredRun>> run = store_.GetRun(target.serial, target.run_id);
  if (!run.ok()) return SetProblem(res, run.status());
  if (!*run) return SetProblem(res, Status::Internal("a run vanished after a change"));
  SendJson(res, 200, RunJson(**run, false));
}

void HttpApi::Release(const httplib::Request& req, httplib::Response& res) {
  const std::optional<RunTarget> target = AdminTarget(req, res);
  if (!target) return;
  if (Status s = store_.Release(target->serial, target->run_id, target->actor); !s.ok()) {
    return SetProblem(res, s);
  }
  SendRun(*target, res);
}

void HttpApi::Reject(const httplib::Request& req, httplib::Response& res) {
  const std::optional<RunTarget> target = AdminTarget(req, res);
  if (!target) return;
  const json body = json::parse(req.body, nullptr, false);
  if (body.is_discarded() || !body.is_object() || !body.contains("reason") ||
      !body["reason"].is_string() || text::Trim(body["reason"].get<std::string>()).empty()) {
    return SetProblem(res, 400, "a reject needs a JSON body {\"reason\": \"...\"} saying why");
  }
  if (Status s = store_.Reject(target->serial, target->run_id, body["reason"], target->actor);
      !s.ok()) {
    return SetProblem(res, s);
  }
  SendRun(*target, res);
}

void HttpApi::Drift(const httplib::Request& req, httplib::Response& res) {
  if (!Authorize(req, res, Scope::kRead)) return;
  const std::optional<std::string> serial = Serial(req, res);
  if (!serial) return;
  Result<std::vector<StoredRun>> runs = store_.AcceptedRuns(*serial, "six_position");
  if (!runs.ok()) return SetProblem(res, runs.status());
  Result<std::vector<StoredRun>> allan = store_.AcceptedRuns(*serial, "allan");
  if (!allan.ok()) return SetProblem(res, allan.status());
  if (runs->empty() && allan->empty()) {
    return SetProblem(res, 404, "device " + *serial + " has no accepted run");
  }
  // Noise terms over time, one entry per Allan run, oldest first.
  json noise = json::array();
  for (const StoredRun& r : *allan) {
    json entry = NoiseSummary(json::parse(r.calibration_json));
    entry["run_id"] = std::to_string(r.run_id);
    entry["recorded_at"] = FormatRfc3339(r.recorded_at_unix_s);
    noise.push_back(std::move(entry));
  }
  std::vector<RunParameters> parameters;
  json ids = json::array();
  for (const StoredRun& r : *runs) {
    Result<RunParameters> p =
        RunParametersFromJson(json::parse(r.calibration_json), "run " + std::to_string(r.run_id));
    if (!p.ok()) return SetProblem(res, Status::Internal(p.status().message()));
    p->run_id = std::to_string(r.run_id);
    p->recorded_at_unix_s = r.recorded_at_unix_s;
    parameters.push_back(std::move(p.value()));
    ids.push_back(std::to_string(r.run_id));
  }
  if (parameters.size() < 2) {
    return SendJson(res, 200, {{"device", *serial},
                               {"runs", ids},
                               {"differences", json::array()},
                               {"repeatability", nullptr},
                               {"flags", json::array()},
                               {"noise", noise},
                               {"note", "run-to-run statistics need at least two accepted "
                                        "six-position runs"}});
  }
  Result<RunToRun> drift = ComputeRunToRun(std::move(parameters), {});
  if (!drift.ok()) return SetProblem(res, Status::Internal(drift.status().message()));
  json body = ToJson(*drift);
  body["device"] = *serial;
  body["noise"] = noise;
  SendJson(res, 200, body);
}

}  // namespace imucal
