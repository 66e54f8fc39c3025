#include "domain/fleet.h"

#include <optional>

#include "core/parallel.h"
#include "domain/drift.h"
#include "domain/json_text.h"
#include "domain/rfc3339.h"

namespace imucal {
namespace {

using nlohmann::json;

Result<FleetDevice> ReadDevice(Store& store, DeviceRecord record) {
  Result<CalibrationDue> due = DeviceDue(store, record);
  if (!due.ok()) return due.status();
  Result<std::size_t> flags = CountDriftFlags(store, record.serial);
  if (!flags.ok()) return flags.status();
  return FleetDevice{std::move(record), std::move(*due), *flags};
}

Result<std::vector<FleetDevice>> ReadFleet(Store& store) {
  std::vector<DeviceRecord> records;
  std::optional<std::string> after;
  for (;;) {
    constexpr int kPage = 500;
    Result<std::vector<DeviceRecord>> page = store.ListDevices(kPage, after);
    if (!page.ok()) return page.status();
    const bool full = static_cast<int>(page->size()) == kPage;
    for (DeviceRecord& d : *page) records.push_back(std::move(d));
    if (!full) break;
    after = records.back().serial;
  }
  // Devices are independent, and the stores read on several connections at once.
  std::vector<std::optional<Result<FleetDevice>>> read(records.size());
  ParallelFor(records.size(), [&](std::size_t i) { read[i] = ReadDevice(store, std::move(records[i])); });
  std::vector<FleetDevice> devices;
  devices.reserve(read.size());
  for (std::optional<Result<FleetDevice>>& d : read) {
    if (!d->ok()) return d->status();
    devices.push_back(std::move(d->value()));
  }
  return devices;
}

json Entry(const FleetDevice& device, double now_unix_s) {
  const DeviceRecord& d = device.record;
  json released = json::object();
  for (const auto& [kind, run_id] : d.released_runs) released[kind] = std::to_string(run_id);
  json latest = nullptr;
  if (d.latest) {
    latest = {{"run_id", std::to_string(d.latest->run_id)},
              {"kind", d.latest->kind},
              {"mode", d.latest->mode},
              {"recorded_at", FormatRfc3339(d.latest->recorded_at_unix_s)}};
  }
  json entry = {{"serial", d.serial},
                {"runs", d.runs},
                {"latest_run", latest},
                {"released_runs", released},
                {"flags", device.drift_flags}};
  entry.update(DueJson(device.due, now_unix_s));
  return entry;
}

}  // namespace

Result<std::shared_ptr<const std::vector<FleetDevice>>> FleetViews::Devices(std::int64_t version) {
  if (auto devices = devices_.Get(version, "")) return *devices;
  std::lock_guard<std::mutex> lock(read_mutex_);
  if (auto devices = devices_.Get(version, "")) return *devices;  // read while this waited
  reads_.fetch_add(1, std::memory_order_relaxed);
  Result<std::vector<FleetDevice>> read = ReadFleet(store_);
  if (!read.ok()) return read.status();
  auto devices = std::make_shared<const std::vector<FleetDevice>>(std::move(read.value()));
  devices_.Put(version, "", devices);
  return devices;
}

Result<std::shared_ptr<const std::string>> FleetViews::Body(std::int64_t version,
                                                            double now_unix_s) {
  const std::string minute = std::to_string(static_cast<std::int64_t>(now_unix_s / 60));
  if (auto body = bodies_.Get(version, minute)) return *body;
  std::lock_guard<std::mutex> lock(body_mutex_);
  if (auto body = bodies_.Get(version, minute)) return *body;
  Result<std::shared_ptr<const std::vector<FleetDevice>>> devices = Devices(version);
  if (!devices.ok()) return devices.status();
  json list = json::array();
  for (const FleetDevice& d : **devices) list.push_back(Entry(d, now_unix_s));
  const std::size_t count = list.size();
  auto body = std::make_shared<const std::string>(
      Dump(json{{"devices", std::move(list)}, {"count", count}}));
  bodies_.Put(version, minute, body);
  return body;
}

}  // namespace imucal
