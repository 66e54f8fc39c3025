// Where a device's calibration stands: when it falls due (the date of its released
// six-position run plus its profile's calibration interval) and its status, for
// the fleet list, its filters (?due_before=, ?status=) and the device page.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "domain/store.h"

namespace imucal {

struct CalibrationDue {
  std::optional<double> calibrated_at_unix_s;  // recorded_at of the released six-position run
  std::optional<int> interval_days;            // the device's profile's
  std::optional<double> due_at_unix_s;
  // Out of tolerance with what it applies now: its latest six-position run found
  // it out as found and is not released (the adjustment is not in use yet), or its
  // current run (released, else latest) is out as left.
  bool failed = false;

  // "failed"; "overdue": due_at has passed at `now_unix_s`; "uncalibrated": no
  // released six-position run; "current" otherwise. In that order of precedence.
  std::string_view StatusAt(double now_unix_s) const;
};

// The statuses ?status= accepts.
bool IsCalibrationStatus(std::string_view status);

// What the store says of the device's due date; the same at any time until the
// store changes.
Result<CalibrationDue> DeviceDue(Store& store, const DeviceRecord& device);

// {calibrated_at, calibration_interval_days, due_at, calibration_status} at now.
nlohmann::json DueJson(const CalibrationDue& due, double now_unix_s);

}  // namespace imucal
