// Unit names and conversion factors.
#include "core/units.h"

#include <string>

namespace imucal {

double ToSI(AccelUnit unit) {
  return unit == AccelUnit::kG ? kStandardGravity_m_s2 : 1.0;
}

double ToSI(GyroUnit unit) {
  return unit == GyroUnit::kDegPerSecond ? kRadPerDeg : 1.0;
}

Result<AccelUnit> ParseAccelUnit(std::string_view name) {
  if (name == "m/s2") return AccelUnit::kMetersPerSecond2;
  if (name == "g") return AccelUnit::kG;
  return Status::InvalidInput("accel_unit '" + std::string(name) +
                              "' is not one of m/s2, g");
}

Result<GyroUnit> ParseGyroUnit(std::string_view name) {
  if (name == "rad/s") return GyroUnit::kRadPerSecond;
  if (name == "deg/s") return GyroUnit::kDegPerSecond;
  return Status::InvalidInput("gyro_unit '" + std::string(name) +
                              "' is not one of rad/s, deg/s");
}

std::string_view Name(AccelUnit unit) {
  return unit == AccelUnit::kG ? "g" : "m/s2";
}

std::string_view Name(GyroUnit unit) {
  return unit == GyroUnit::kDegPerSecond ? "deg/s" : "rad/s";
}

}  // namespace imucal
