#include "domain/calibration_due.h"

#include "domain/json_text.h"
#include "domain/profiles.h"
#include "domain/rfc3339.h"
#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

// The kind whose released run starts a device's calibration interval.
std::string Kind() { return std::string(SixPositionKind().name()); }

// Whether the document's `block` (as_found, as_left) was judged out of tolerance.
bool Failed(const json& doc, const char* block) {
  const json::json_pointer verdict("/" + std::string(block) + "/conformity/verdict");
  return doc.is_object() && doc.contains(verdict) && doc[verdict] == "fail";
}

}  // namespace

bool IsCalibrationStatus(std::string_view status) {
  return status == "failed" || status == "overdue" || status == "uncalibrated" || status == "current";
}

Result<CalibrationDue> DeviceDue(Store& store, const DeviceRecord& device) {
  CalibrationDue due;
  Result<std::optional<StoredRun>> current = store.CurrentRun(device.serial, Kind());
  if (!current.ok()) return current.status();
  const json current_doc = *current ? ParseWithoutDetail((*current)->calibration_json) : json();
  if (*current && (*current)->released) {
    due.calibrated_at_unix_s = (*current)->recorded_at_unix_s;
  }
  Result<std::optional<EffectiveProfile>> profile =
      DeviceProfile(store, device.serial, ProductCodeOf(current_doc));
  if (!profile.ok()) return profile.status();
  if (*profile) due.interval_days = (*profile)->profile.calibration_interval_days;
  if (due.calibrated_at_unix_s && due.interval_days) {
    due.due_at_unix_s = *due.calibrated_at_unix_s + 86400.0 * *due.interval_days;
  }
  Result<std::optional<StoredRun>> latest = store.LatestRun(device.serial, Kind());
  if (!latest.ok()) return latest.status();
  // Unreleased, the latest run is the current one unless another is released.
  const bool latest_is_current = *latest && *current && (*latest)->run_id == (*current)->run_id;
  due.failed =
      (*latest && !(*latest)->released &&
       Failed(latest_is_current ? current_doc : ParseWithoutDetail((*latest)->calibration_json),
              "as_found")) ||
      Failed(current_doc, "as_left");
  return due;
}

std::string_view CalibrationDue::StatusAt(double now_unix_s) const {
  if (failed) return "failed";
  if (due_at_unix_s && *due_at_unix_s < now_unix_s) return "overdue";
  if (!calibrated_at_unix_s) return "uncalibrated";
  return "current";
}

json DueJson(const CalibrationDue& due, double now_unix_s) {
  const auto time = [](const std::optional<double>& t) {
    return t ? json(FormatRfc3339(*t)) : json(nullptr);
  };
  return {{"calibrated_at", time(due.calibrated_at_unix_s)},
          {"calibration_interval_days",
           due.interval_days ? json(*due.interval_days) : json(nullptr)},
          {"due_at", time(due.due_at_unix_s)},
          {"calibration_status", due.StatusAt(now_unix_s)}};
}

}  // namespace imucal
