#include "domain/calibration_due.h"

#include "domain/profiles.h"
#include "domain/rfc3339.h"
#include "domain/run_digest.h"
#include "domain/run_kind.h"

namespace imucal {
namespace {

using nlohmann::json;

// The kind whose released run starts a device's calibration interval.
std::string Kind() { return std::string(SixPositionKind().name()); }

}  // namespace

bool IsCalibrationStatus(std::string_view status) {
  return status == "failed" || status == "overdue" || status == "uncalibrated" || status == "current";
}

Result<CalibrationDue> DeviceDue(Store& store, const DeviceRecord& device) {
  CalibrationDue due;
  Result<std::optional<StoredRun>> current = store.CurrentRun(device.serial, Kind());
  if (!current.ok()) return current.status();
  const RunDigest current_digest = *current ? DigestOf(**current) : RunDigest();
  if (*current && (*current)->released) {
    due.calibrated_at_unix_s = (*current)->recorded_at_unix_s;
  }
  Result<std::optional<EffectiveProfile>> profile =
      DeviceProfile(store, device.serial, current_digest.product_code);
  if (!profile.ok()) return profile.status();
  if (*profile) due.interval_days = (*profile)->profile.calibration_interval_days;
  if (due.calibrated_at_unix_s && due.interval_days) {
    due.due_at_unix_s = *due.calibrated_at_unix_s + 86400.0 * *due.interval_days;
  }
  Result<std::optional<StoredRun>> latest = store.LatestRun(device.serial, Kind());
  if (!latest.ok()) return latest.status();
  due.failed = (*latest && !(*latest)->released && DigestOf(**latest).as_found_failed) ||
               current_digest.as_left_failed;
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
