// The HTTP API of DESIGN.md ("The service") over a Store: routes, auth, problem
// documents, limits.
#pragma once

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "api/http.h"

#include "api/calibration_request.h"
#include "api/exports.h"
#include "api/metrics.h"
#include "api/store.h"
#include "api/versioned_cache.h"

namespace imucal {

struct ApiOptions {
  bool anonymous_read = false;               // GETs without a key
  std::size_t max_upload_bytes = 64u << 20;  // largest request body
  int max_page_size = 100;                   // largest `limit` of a list
  std::string openapi_json;                  // served at /openapi.json
  // The dashboard's files (web/), by name: index.html is served at / and at each
  // page's address, the others at /web/NAME.
  std::map<std::string, std::string> web_files;
  std::function<double()> now_unix_s;        // the clock; system time when empty
  // Receives one JSON line per request (the access log); none when empty.
  std::function<void(const std::string& line)> access_log;
  // The HTTP server's gauges for /metrics; zeros when empty.
  std::function<ServerGauges()> server_gauges;
};

// One route: method and path as the OpenAPI document writes them.
struct RouteSpec {
  std::string method;  // "get", "post"
  std::string path;    // "/v1/devices/{serial}/runs"
};

class HttpApi {
 public:
  HttpApi(Store& store, ApiOptions options);

  // Registers every route, the error and exception handlers and the body limit.
  void Install(httplib::Server* server);

  // The routes Install registers.
  static std::vector<RouteSpec> Routes();

  // Around the requests a server answers on one thread in one batch, every one of
  // them received before BeginBatch: the store's change version is read once for
  // the batch, not once per request; each request still sees every change
  // committed before it arrived.
  void BeginBatch();
  void EndBatch();

  // Requests answered from memory or one indexed read, quick enough for a server to
  // answer on its event threads: the calibration lookup, /livez, /readyz, /metrics.
  // `path` without its query.
  static bool IsQuick(std::string_view method, std::string_view path);

 private:
  using Handler = void (HttpApi::*)(const httplib::Request&, httplib::Response&);
  struct Route {
    const char* method;
    const char* path;
    Handler handler;
  };
  static const std::vector<Route>& RouteTable();

  void Livez(const httplib::Request&, httplib::Response&);
  void MetricsText(const httplib::Request&, httplib::Response&);
  void Readyz(const httplib::Request&, httplib::Response&);
  void OpenApi(const httplib::Request&, httplib::Response&);
  void Calibrate(const httplib::Request&, httplib::Response&);
  void ListDevices(const httplib::Request&, httplib::Response&);
  void GetDevice(const httplib::Request&, httplib::Response&);
  void Upload(const httplib::Request&, httplib::Response&);
  void ListRuns(const httplib::Request&, httplib::Response&);
  void GetRun(const httplib::Request&, httplib::Response&);
  void CurrentCalibration(const httplib::Request&, httplib::Response&);
  void Release(const httplib::Request&, httplib::Response&);
  void Reject(const httplib::Request&, httplib::Response&);
  void Drift(const httplib::Request&, httplib::Response&);
  void RunSamples(const httplib::Request&, httplib::Response&);
  void DashboardPage(const httplib::Request&, httplib::Response&);
  void WebAsset(const httplib::Request&, httplib::Response&);

  // The run a release or reject names, after authorizing an admin and validating
  // the serial and run id; nullopt after filling res with the error.
  struct RunTarget {
    std::string actor, serial;
    std::int64_t run_id;
  };
  std::optional<RunTarget> AdminTarget(const httplib::Request& req, httplib::Response& res);
  // The run a read names (after authorizing a reader and validating the serial and
  // run id), or nullopt after filling res with the error (401, 403, 400, 404).
  std::optional<StoredRun> ReadableRun(const httplib::Request& req, httplib::Response& res);
  void SendRun(const RunTarget& target, httplib::Response& res);

  // A device's calibration lookup in a format (the body, its ETag and type), or
  // nullopt when the device has no run to serve.
  struct Lookup {
    std::string body, etag, content_type;
  };
  Result<std::optional<Lookup>> BuildLookup(const std::string& serial, ExportFormat format);
  static Lookup Tagged(std::string body, std::string content_type);

  // Parses the calibration inputs and runs the core on them; nullopt after filling
  // res with the error (415, 400, or 422 for data that cannot be calibrated).
  std::optional<ComputedCalibration> ParseAndCompute(const httplib::Request& req,
                                                     httplib::Response& res,
                                                     CalibrationRequest* request);

  // The caller's key id ("anonymous" for allowed anonymous reads), or nullopt
  // after filling res with 401 or 403.
  std::optional<std::string> Authorize(const httplib::Request& req, httplib::Response& res,
                                       Scope needed);
  // The store's change version, read once per request: the caches' key.
  Result<std::int64_t> ChangeVersion();
  // The store's key, through a cache valid until anything stored changes.
  Result<std::optional<ApiKey>> FindKey(const std::string& key_id);
  double Now() const;

  // After each response: metrics and the access log line.
  void AfterResponse(const httplib::Request& req, const httplib::Response& res);

  Store& store_;
  ApiOptions options_;
  Metrics metrics_;
  // Lookups are what fleets poll; both caches are emptied when the store changes.
  VersionedCache<std::shared_ptr<const Lookup>> lookups_{4096};  // shared, not copied
  VersionedCache<ApiKey> keys_{1024};
};

}  // namespace imucal
