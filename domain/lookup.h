// What a device applies now (GET /v1/devices/{serial}/calibration): each part,
// accelerometer, gyroscope, noise and thermal, from the current run of the kinds that
// supply it (RunKind::LookupPart, rank); composed once per format and kept until
// the store changes; its ETag, and If-None-Match.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "domain/exports.h"
#include "domain/store.h"
#include "domain/versioned_cache.h"

namespace imucal {

struct Lookup {
  std::string body, etag, content_type;
  std::string filename = {};  // a download's name (DownloadName); "" for the JSON
};

// The lookup document: {device, run_id, source, recorded_at, mode, gravity_m_s2
// (of the accelerometer's run), accelerometer, gyroscope, noise (null without an
// Allan run), thermal ({accelerometer, gyroscope} models, null without a thermal
// run), calibration_temperature_c (the accelerometer's run's mean temperature, at
// which its biases hold; null when unknown), sources {part: {run_id, kind, source,
// recorded_at, temperature_c}}}. Current run of
// a kind: its released run, else its latest accepted one. Among kinds supplying a
// part the highest rank wins, then a released run, then the most recent.
// nullopt when no run supplies the accelerometer.
Result<std::optional<nlohmann::json>> ComposeLookup(Store& store, const std::string& serial);

class Lookups {
 public:
  explicit Lookups(Store& store) : store_(store) {}

  // The lookup in `format` as cached at `version`, or nullptr: what may be served
  // without touching the store.
  std::shared_ptr<const Lookup> Cached(const std::string& serial, ExportFormat format,
                                       const ExportTarget& target, std::int64_t version);

  // Cached, or built and cached; a file for ids or an IMU instance (ExportTarget)
  // is built each time and not kept. kNotFound when the device has nothing to serve;
  // kInvalidInput when the format cannot hold what it has (an export's refusal).
  // When the store is unavailable, the last lookup built for the device and
  // format, if any (a partitioned replica may serve it while another writes).
  Result<std::shared_ptr<const Lookup>> Get(const std::string& serial, ExportFormat format,
                                            const ExportTarget& target, std::int64_t version);

  // Lookups evicted from the cache to make room for others (4096 at most are kept,
  // and as many last-known ones).
  std::uint64_t Evictions() const { return cache_.Evictions(); }

 private:
  Result<Lookup> Build(const std::string& serial, ExportFormat format, const ExportTarget& target);

  Store& store_;
  VersionedCache<std::shared_ptr<const Lookup>> cache_{4096};  // shared, never copied
};

// The ETag of an export (px4, ardupilot, kalibr): weak, of its lines that set
// something, without the comment lines ('#'), which name runs and explain. A file
// whose settings stay the same keeps its tag, so fleets polling with
// If-None-Match re-apply only a change (RFC 9110 §8.8.1: equal in use, not in bytes).
std::string ExportSettingsTag(std::string_view body);

// Whether an If-None-Match header matches `etag` (weak comparison, RFC 9110
// §13.1.2): "*", or one of a comma-separated list, W/ prefixes ignored.
bool IfNoneMatch(std::string_view header, std::string_view etag);

}  // namespace imucal
