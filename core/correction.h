// The correction a device applies to a raw triad reading: x = C (r − b).
#pragma once

#include <Eigen/Core>

#include "core/recording.h"

namespace imucal {

// r and b are in the unit the readings were calibrated in (SI, or ADC counts for
// a multi-position calibration of raw counts); C takes r − b to SI.
struct Correction {
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();  // C = (I + M)⁻¹
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();      // b, in the readings' unit
};

inline Eigen::Vector3d Apply(const Correction& c, const Eigen::Vector3d& raw) {
  return c.matrix * (raw - c.offset);
}

// Corrects every sample of `recording` in place: accelerometer channels with
// `accel`, gyroscope channels with `gyro`. A sample with a NaN channel stays NaN.
void ApplyToRecording(const Correction& accel, const Correction& gyro, Recording* recording);

}  // namespace imucal
