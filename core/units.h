// Input units of recordings, and their conversion to the SI units used inside core.
#pragma once

#include <string_view>

#include "core/status.h"

namespace imucal {

// Standard gravity, used only to convert readings given in g (a unit, not the
// local gravity of a calibration; BIPM SI Brochure, 9th ed., table 8).
inline constexpr double kStandardGravity_m_s2 = 9.80665;
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kRadPerDeg = kPi / 180.0;

enum class AccelUnit { kMetersPerSecond2, kG };
enum class GyroUnit { kRadPerSecond, kDegPerSecond };

// Units a recording was written in. Defaults follow Xsens MT Manager exports.
struct InputUnits {
  AccelUnit accel = AccelUnit::kMetersPerSecond2;  // "m/s2" or "g"
  GyroUnit gyro = GyroUnit::kRadPerSecond;         // "rad/s" or "deg/s"
};

// Factor taking a reading in `unit` to SI.
double ToSI(AccelUnit unit);
double ToSI(GyroUnit unit);

// The names used on the command line and in the API: "m/s2", "g", "rad/s", "deg/s".
Result<AccelUnit> ParseAccelUnit(std::string_view name);
Result<GyroUnit> ParseGyroUnit(std::string_view name);
std::string_view Name(AccelUnit unit);
std::string_view Name(GyroUnit unit);

}  // namespace imucal
