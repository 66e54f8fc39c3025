#include "api/fleet.h"

#include <optional>
#include <vector>

#include "api/calibration_due.h"
#include "api/drift.h"
#include "api/rfc3339.h"
#include "core/parallel.h"

namespace imucal {
namespace {

using nlohmann::json;

// One device's entry: what the device list shows of it.
Result<json> Entry(Store& store, const DeviceRecord& d, double now_unix_s) {
  Result<CalibrationDue> due = DeviceDue(store, d, now_unix_s);
  if (!due.ok()) return due.status();
  Result<std::size_t> flags = CountDriftFlags(store, d.serial);
  if (!flags.ok()) return flags.status();
  json released = json::object();
  for (const auto& [kind, run_id] : d.released_runs) released[kind] = std::to_string(run_id);
  json latest = nullptr;
  if (d.latest) {
    latest = {{"run_id", std::to_string(d.latest->run_id)},
              {"kind", d.latest->kind},
              {"mode", d.latest->mode},
              {"recorded_at", FormatRfc3339(d.latest->recorded_at_unix_s)}};
  }
  json device = {{"serial", d.serial},
                 {"runs", d.runs},
                 {"latest_run", latest},
                 {"released_runs", released},
                 {"flags", *flags}};
  device.update(DueJson(*due));
  return device;
}

}  // namespace

Result<json> ComposeFleet(Store& store, double now_unix_s) {
  std::vector<DeviceRecord> devices;
  std::optional<std::string> after;
  for (;;) {
    constexpr int kPage = 500;
    Result<std::vector<DeviceRecord>> page = store.ListDevices(kPage, after);
    if (!page.ok()) return page.status();
    const bool full = static_cast<int>(page->size()) == kPage;
    for (DeviceRecord& d : *page) devices.push_back(std::move(d));
    if (!full) break;
    after = devices.back().serial;
  }
  // Devices are independent, and the stores read on several connections at once.
  std::vector<std::optional<Result<json>>> entries(devices.size());
  ParallelFor(devices.size(), [&](std::size_t i) { entries[i] = Entry(store, devices[i], now_unix_s); });
  json list = json::array();
  for (std::optional<Result<json>>& entry : entries) {
    if (!entry->ok()) return entry->status();
    list.push_back(std::move(entry->value()));
  }
  const std::size_t count = list.size();
  return json{{"devices", std::move(list)}, {"count", count}};
}

}  // namespace imucal
