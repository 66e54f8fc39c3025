// Applying corrections to recordings.
#include "core/correction.h"

namespace imucal {

void ApplyToRecording(const Correction& accel, const Correction& gyro, Recording* rec) {
  for (int sensor = 0; sensor < 2; ++sensor) {
    const Correction& c = sensor == 0 ? accel : gyro;
    auto& x = rec->channels[3 * sensor];
    auto& y = rec->channels[3 * sensor + 1];
    auto& z = rec->channels[3 * sensor + 2];
    for (std::size_t i = 0; i < rec->size(); ++i) {
      const Eigen::Vector3d v = Apply(c, {x[i], y[i], z[i]});
      x[i] = v.x();
      y[i] = v.y();
      z[i] = v.z();
    }
  }
}

}  // namespace imucal
