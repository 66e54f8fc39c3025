// The service's Prometheus metrics (text exposition format 0.0.4): requests by
// route, method and status, a latency histogram per route and method, uploads by
// result, calibration failures,
// database busy waits, lookup cache evictions, and the HTTP server's open
// connections and requests waiting for a worker. No label carries a device.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <tuple>

namespace imucal {

// What the HTTP server reports of itself, at the moment of a scrape.
// What the API's parts count: the store, the lookup cache, the fleet's views.
struct PartCounters {
  std::uint64_t db_write_waits = 0;
  std::uint64_t lookup_cache_evictions = 0;
  std::uint64_t fleet_reads = 0;
};

// What the server around the API reports (server/service.cc).
struct ServerGauges {
  std::size_t open_connections = 0;
  std::size_t waiting_for_worker = 0;  // requests received, no worker free yet
  std::uint64_t log_lines_dropped = 0;  // a counter: since the process started
};

class Metrics {
 public:
  // `route` is the template the path matched ("/v1/devices/{serial}/runs"),
  // whatever the answer, "unmatched" for a path no route has, or "unparsed" for a
  // request refused on its head; never a path. A method other than the nine of RFC
  // 9110 is counted as "OTHER", so no client makes new series. An upload (POST
  // kUploadRoute) counts by its answer: 201 created, 200 duplicate (the same
  // content again), another 4xx refused, 5xx failed.
  void RecordRequest(std::string_view route, std::string_view method, int status, double seconds);
  // The path template of a device's runs, which the route table registers its
  // upload (and history) under.
  static constexpr const char* kUploadRoute = "/v1/devices/{serial}/runs";
  void RecordCalibrationFailure();

  std::string Render(const PartCounters& parts, const ServerGauges& server) const;

 private:
  // From 50 µs: a lookup answered from memory takes about 0.1 ms.
  static constexpr std::array<double, 17> kBuckets = {
      0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025,
      0.05,    0.1,    0.25,    0.5,    1,     2.5,    5,     10};
  struct Histogram {
    std::array<std::uint64_t, kBuckets.size()> counts{};  // per bucket, not cumulative
    std::uint64_t count = 0;
    double sum = 0;
  };

  mutable std::mutex mutex_;
  std::map<std::tuple<std::string, std::string, int>, std::uint64_t> requests_;
  std::map<std::pair<std::string, std::string>, Histogram> latency_;  // by route, method
  std::uint64_t uploads_created_ = 0, uploads_duplicate_ = 0, uploads_refused_ = 0,
                uploads_failed_ = 0, calibration_failures_ = 0;
};

}  // namespace imucal
