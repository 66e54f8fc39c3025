#include "api/fleet.h"

#include "api/calibration_due.h"
#include "api/drift.h"
#include "api/rfc3339.h"

namespace imucal {

using nlohmann::json;

Result<json> ComposeFleet(Store& store, double now_unix_s) {
  json devices = json::array();
  std::optional<std::string> after;
  for (;;) {
    constexpr int kPage = 500;
    Result<std::vector<DeviceRecord>> page = store.ListDevices(kPage, after);
    if (!page.ok()) return page.status();
    for (const DeviceRecord& d : *page) {
      Result<CalibrationDue> due = DeviceDue(store, d, now_unix_s);
      if (!due.ok()) return due.status();
      Result<std::optional<json>> drift = ComposeDrift(store, d.serial);
      if (!drift.ok()) return drift.status();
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
                     {"flags", *drift ? (**drift)["flags"].size() : 0}};
      device.update(DueJson(*due));
      devices.push_back(std::move(device));
    }
    if (static_cast<int>(page->size()) < kPage) break;
    after = page->back().serial;
  }
  const std::size_t count = devices.size();
  return json{{"devices", std::move(devices)}, {"count", count}};
}

}  // namespace imucal
