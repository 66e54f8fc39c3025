// The fleet at a glance (GET /v1/fleet): every device with what the device list
// shows, in one answer: its latest run, releases, drift flags, and where its
// calibration stands. What the dashboard's first page reads instead of one drift
// request per device; and what filtered device lists (?status=, ?due_before=) are
// answered from, rather than a scan of the store per request.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "domain/calibration_due.h"
#include "domain/store.h"
#include "domain/versioned_cache.h"

namespace imucal {

// One device as the fleet's views show it.
struct FleetDevice {
  DeviceRecord record;
  CalibrationDue due;
  std::size_t drift_flags = 0;
};

// The fleet at a store change version: read from the store once per version, by
// one request while any others wait for it, and shared by all of them. Its
// memory is one copy of the fleet, and one body of GET /v1/fleet.
class FleetViews {
 public:
  explicit FleetViews(Store& store) : store_(store) {}

  // Every device, by serial.
  Result<std::shared_ptr<const std::vector<FleetDevice>>> Devices(std::int64_t version);

  // GET /v1/fleet's body: {devices [{serial, runs, latest_run {run_id, kind,
  // recorded_at, mode} | null, released_runs, flags, calibration_status, due_at,
  // ...}], count}, by serial; made again each minute, as due dates pass.
  Result<std::shared_ptr<const std::string>> Body(std::int64_t version, double now_unix_s);

  // Times the fleet was read from the store.
  std::uint64_t Reads() const { return reads_.load(std::memory_order_relaxed); }

 private:
  Store& store_;
  std::mutex read_mutex_, body_mutex_;  // one reading, one body made, at a time
  VersionedCache<std::shared_ptr<const std::vector<FleetDevice>>> devices_{1};
  VersionedCache<std::shared_ptr<const std::string>> bodies_{1};  // by minute
  std::atomic<std::uint64_t> reads_{0};
};

}  // namespace imucal
