// Metrics bookkeeping and rendering.
#include "http/metrics.h"

#include <cstdio>
#include <utility>

namespace imucal {

namespace {

std::string_view MethodLabel(std::string_view method) {
  for (std::string_view known :
       {"GET", "HEAD", "POST", "PUT", "DELETE", "OPTIONS", "PATCH", "TRACE", "CONNECT"}) {
    if (method == known) return known;
  }
  return "OTHER";
}

}  // namespace

void Metrics::RecordRequest(std::string_view route, std::string_view method, int status,
                            double seconds) {
  // Keys are built before the lock is taken: many workers record at once.
  const std::string_view method_label = MethodLabel(method);
  std::tuple<std::string, std::string, int> key{route, method_label, status};
  std::pair<std::string, std::string> series{route, method_label};
  std::lock_guard<std::mutex> lock(mutex_);
  ++requests_[std::move(key)];
  if (route == std::string_view(kUploadRoute) && method_label == "POST") {
    ++(status == 201   ? uploads_created_
       : status == 200 ? uploads_duplicate_
       : status < 500  ? uploads_refused_
                       : uploads_failed_);
  }
  Histogram& h = latency_[std::move(series)];
  std::size_t b = 0;
  while (b < kBuckets.size() && seconds > kBuckets[b]) ++b;
  if (b < kBuckets.size()) ++h.counts[b];
  ++h.count;
  h.sum += seconds;
}

void Metrics::RecordCalibrationFailure() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++calibration_failures_;
}

std::string Metrics::Render(const PartCounters& parts, const ServerGauges& server) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string out;
  char line[1024];
  out += "# HELP imucal_http_requests_total HTTP requests by route, method and status.\n"
         "# TYPE imucal_http_requests_total counter\n";
  for (const auto& [key, n] : requests_) {
    std::snprintf(line, sizeof line,
                  "imucal_http_requests_total{route=\"%s\",method=\"%s\",status=\"%d\"} %llu\n",
                  std::get<0>(key).c_str(), std::get<1>(key).c_str(), std::get<2>(key),
                  static_cast<unsigned long long>(n));
    out += line;
  }
  out += "# HELP imucal_http_request_duration_seconds Time from the request's headers to its "
         "response written.\n# TYPE imucal_http_request_duration_seconds histogram\n";
  for (const auto& [series, h] : latency_) {
    char labels[256];
    std::snprintf(labels, sizeof labels, "route=\"%s\",method=\"%s\"", series.first.c_str(),
                  series.second.c_str());
    std::uint64_t cumulative = 0;
    for (std::size_t b = 0; b < kBuckets.size(); ++b) {
      cumulative += h.counts[b];
      std::snprintf(line, sizeof line,
                    "imucal_http_request_duration_seconds_bucket{%s,le=\"%g\"} %llu\n", labels,
                    kBuckets[b], static_cast<unsigned long long>(cumulative));
      out += line;
    }
    std::snprintf(line, sizeof line,
                  "imucal_http_request_duration_seconds_bucket{%s,le=\"+Inf\"} %llu\n"
                  "imucal_http_request_duration_seconds_sum{%s} %.9g\n"
                  "imucal_http_request_duration_seconds_count{%s} %llu\n",
                  labels, static_cast<unsigned long long>(h.count), labels, h.sum, labels,
                  static_cast<unsigned long long>(h.count));
    out += line;
  }
  std::snprintf(line, sizeof line,
                "# HELP imucal_uploads_total Uploads by result: created, duplicate (the same "
                "content again), refused (4xx: the request or its data), failed (5xx).\n"
                "# TYPE imucal_uploads_total counter\n"
                "imucal_uploads_total{result=\"created\"} %llu\n"
                "imucal_uploads_total{result=\"duplicate\"} %llu\n"
                "imucal_uploads_total{result=\"refused\"} %llu\n"
                "imucal_uploads_total{result=\"failed\"} %llu\n"
                "# HELP imucal_calibration_failures_total Inputs that could not be calibrated.\n"
                "# TYPE imucal_calibration_failures_total counter\n"
                "imucal_calibration_failures_total %llu\n"
                "# HELP imucal_db_busy_waits_total Times a database writer waited for another.\n"
                "# TYPE imucal_db_busy_waits_total counter\n"
                "imucal_db_busy_waits_total %llu\n",
                static_cast<unsigned long long>(uploads_created_),
                static_cast<unsigned long long>(uploads_duplicate_),
                static_cast<unsigned long long>(uploads_refused_),
                static_cast<unsigned long long>(uploads_failed_),
                static_cast<unsigned long long>(calibration_failures_),
                static_cast<unsigned long long>(parts.db_write_waits));
  out += line;
  std::snprintf(line, sizeof line,
                "# HELP imucal_lookup_cache_evictions_total Lookups evicted from the cache "
                "(current or last known) to make room for another device's.\n"
                "# TYPE imucal_lookup_cache_evictions_total counter\n"
                "imucal_lookup_cache_evictions_total %llu\n"
                "# HELP imucal_fleet_reads_total Times the fleet was read from the store for "
                "its views (GET /v1/fleet, filtered device lists): once per change at most.\n"
                "# TYPE imucal_fleet_reads_total counter\n"
                "imucal_fleet_reads_total %llu\n",
                static_cast<unsigned long long>(parts.lookup_cache_evictions),
                static_cast<unsigned long long>(parts.fleet_reads));
  out += line;
  std::snprintf(line, sizeof line,
                "# HELP imucal_http_open_connections Client connections open now.\n"
                "# TYPE imucal_http_open_connections gauge\n"
                "imucal_http_open_connections %zu\n"
                "# HELP imucal_http_requests_waiting Requests received that wait for a worker.\n"
                "# TYPE imucal_http_requests_waiting gauge\n"
                "imucal_http_requests_waiting %zu\n",
                server.open_connections, server.waiting_for_worker);
  out += line;
  std::snprintf(line, sizeof line,
                "# HELP imucal_log_lines_dropped_total Log lines dropped because stderr was "
                "not read fast enough.\n"
                "# TYPE imucal_log_lines_dropped_total counter\n"
                "imucal_log_lines_dropped_total %llu\n",
                static_cast<unsigned long long>(server.log_lines_dropped));
  out += line;
  return out;
}

}  // namespace imucal
