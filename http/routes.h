// The API's handlers, one per route of http/openapi.json, and what each is given:
// the service's parts (ApiContext) and the request as admitted (Call). Handlers
// return a Reply; they never see the HTTP library.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "domain/fleet.h"
#include "domain/lookup.h"
#include "domain/store.h"
#include "domain/versioned_cache.h"
#include "http/auth.h"
#include "http/http_head.h"
#include "http/metrics.h"
#include "http/problem.h"
#include "http/query.h"
#include "http/router.h"
#include "http/upload_form.h"

namespace imucal {

struct ApiOptions {
  bool anonymous_read = false;               // GETs without a key
  std::size_t max_upload_bytes = 64u << 20;  // largest request body
  int max_page_size = 100;                   // largest `limit` of a list
  std::string openapi_json = {};             // served at /openapi.json
  // The dashboard's files (web/), by name: index.html is served at / and at each
  // page's address, the others at /web/NAME.
  std::map<std::string, std::string> web_files = {};
  std::function<double()> now_unix_s = nullptr;  // the clock; system time when empty
  // Receives one JSON line per request (the access log), without its newline;
  // WriteLogLine (http/log.h) when empty.
  std::function<void(const std::string& line)> access_log = nullptr;
  // The HTTP server's gauges for /metrics; zeros when empty.
  std::function<ServerGauges()> server_gauges = nullptr;
  // Whether the request this thread answers did not arrive in time (its body
  // stalled or trickled): the server's to say, for a 408 instead of a 400.
  std::function<bool()> request_timed_out = nullptr;
  // Whether the server is stopping: a body it cut short is answered 503 (come
  // again, to another replica or after the restart), not 400.
  std::function<bool()> stopping = nullptr;
  // Origins whose browsers may call the API (CORS): "scheme://host[:port]" each,
  // or "*" for any (never with credentials: the API takes keys, not cookies).
  // Empty: CORS off, no Access-Control-* field on any answer.
  std::vector<std::string> cors_origins = {};
};

// Readiness as last checked (Store::CheckReady), kept for a second so that the
// answer to /readyz can come from memory.
struct Readiness {
  std::mutex mutex;
  std::chrono::steady_clock::time_point checked{};
  Status status = Status::Unavailable("not checked yet");
};

struct ApiContext {
  Store& store;
  const ApiOptions& options;
  Metrics& metrics;
  Lookups& lookups;
  Readiness& readiness;
  // The fleet, read once per store version (a fleet of 1000 devices takes more
  // than a second to read), and GET /v1/fleet's body.
  FleetViews& fleet;
  double Now() const;
};

struct Call {
  std::string_view method;  // "GET", "HEAD" or "POST"
  const PathParams& params;
  const QueryParams& query;
  const std::vector<HeaderField>& headers;
  std::string_view body;                // a JSON body as received
  const std::vector<FormPart>& parts;   // a multipart body's parts
  const std::string& actor;             // the caller's key id, or "anonymous"
  std::int64_t version;                 // the store's change version this request reads at

  std::optional<std::string_view> Header(std::string_view name) const;
};

using Handler = Reply (*)(ApiContext&, const Call&);
// A handler that answers from memory alone, or nullopt when it would need the store.
using MemoryHandler = std::optional<Reply> (*)(ApiContext&, const Call&);

namespace routes {

// The service (routes_service.cc).
Reply Livez(ApiContext&, const Call&);
Reply Readyz(ApiContext&, const Call&);
std::optional<Reply> ReadyzFromMemory(ApiContext&, const Call&);
Reply MetricsText(ApiContext&, const Call&);
Reply OpenApi(ApiContext&, const Call&);
Reply ProblemTypePage(ApiContext&, const Call&);  // what a problem document's `type` names
Reply DashboardPage(ApiContext&, const Call&);
Reply WebAsset(ApiContext&, const Call&);

// Devices (routes_devices.cc).
Reply ListDevices(ApiContext&, const Call&);
Reply Fleet(ApiContext&, const Call&);
Reply GetDevice(ApiContext&, const Call&);
Reply CurrentCalibration(ApiContext&, const Call&);
std::optional<Reply> CurrentCalibrationFromMemory(ApiContext&, const Call&);
Reply Drift(ApiContext&, const Call&);
Reply Thermal(ApiContext&, const Call&);

// Runs (routes_runs.cc).
Reply Upload(ApiContext&, const Call&);
Reply Calibrate(ApiContext&, const Call&);
Reply ListRuns(ApiContext&, const Call&);
Reply GetRun(ApiContext&, const Call&);
Reply Release(ApiContext&, const Call&);
Reply Reject(ApiContext&, const Call&);
Reply RunSamples(ApiContext&, const Call&);

// Lab records (routes_records.cc): profiles and certificates.
Reply GetModelProfile(ApiContext&, const Call&);
Reply AddModelProfile(ApiContext&, const Call&);
Reply GetDeviceProfile(ApiContext&, const Call&);
Reply AddDeviceProfile(ApiContext&, const Call&);
Reply Certificate(ApiContext&, const Call&);

// A name in the path (the parameter `param`): 1 to 64 letters, digits, '.', '_' or
// '-', and not only dots (".", ".." name nothing); kMalformed naming `what` otherwise.
Result<std::string> PathName(const Call& call, const char* param, const char* what);
// The device serial in the path, so checked.
Result<std::string> Serial(const Call& call);

// Whether the request's Content-Type is `type` (case-insensitive, parameters
// such as "; charset=utf-8" allowed).
bool ContentTypeIs(const Call& call, std::string_view type);

// The run the path names (serial and run_id checked); kNotFound when there is none.
Result<StoredRun> NamedRun(ApiContext& c, const Call& call);

}  // namespace routes
}  // namespace imucal
