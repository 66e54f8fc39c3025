// Multi-position calibration from one continuous recording held still in many
// orientations: D. Tedaldi, A. Pretto, E. Menegatti, "A robust and easy to
// implement method for IMU calibration without external equipments", ICRA 2014
// (the method of imu_tk).
//
// Models (the paper's eqs. 8-10, with imu_tk's sign of the bias):
//   accelerometer  a = Tᵃ Kᵃ (r − bᵃ),  Tᵃ = [1 −α_yz α_zy; 0 1 −α_zx; 0 0 1]
//   gyroscope      ω = Tᵍ Kᵍ (r − bᵍ),  Tᵍ = [1 −γ_yz γ_zy; γ_xz 1 −γ_zx; −γ_xy γ_yx 1]
// r the raw reading in its unit (ADC counts, m/s², g, rad/s, deg/s), K diagonal
// (SI per input unit), b in the input unit. The accelerometer frame is the body
// frame (its x axis and its xy plane define it); the gyroscope's six angles align
// it to that frame.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/correction.h"
#include "core/option_bounds.h"
#include "core/status.h"
#include "core/triaxial_reader.h"
#include "core/units.h"

namespace imucal {

struct MultiPositionOptions {
  // Local gravity, the magnitude every static pose must have: give the site's (the
  // API and the CLI pass WGS-84 normal gravity at its latitude and height, or a
  // measured value). The default is standard gravity, which is no site's; imu_tk's
  // own default, 9.81, is neither.
  double gravity_m_s2 = kStandardGravity_m_s2;
  static constexpr Bounds kInitStaticBounds{1, 3600};
  double init_static_s = 50;    // the still period the recording starts with
  double window_s = 2;          // sliding window of the static detector
  double min_interval_s = 2;    // a static interval shorter than this is not used
  int min_intervals = 9;        // the paper needs at least 9 distinct orientations
  double distinct_deg = 10;     // two poses closer than this are one orientation
  // The readings were converted to SI (m/s2, g, rad/s, deg/s given): a fitted scale
  // more than 20 % from 1 means the unit was wrong, and is refused. False for ADC
  // counts, whose scale the fit finds.
  bool accel_in_si = false;
  bool gyro_in_si = false;

  Status Check() const;  // gravity_m_s2 and init_static_s within their bounds
};

struct StaticInterval {
  double start_s = 0, end_s = 0;
  std::size_t first = 0, last = 0;    // accelerometer samples [first, last)
  Eigen::Vector3d accel_mean_raw = Eigen::Vector3d::Zero();  // input unit
  double gravity_residual_m_s2 = 0;   // |a| − g after calibration
  std::optional<double> gyro_residual_rad;  // angle between the predicted and the
                                            // measured gravity direction at this
                                            // interval's start (not for the first)
};

struct TedaldiTriad {
  Eigen::Matrix3d t = Eigen::Matrix3d::Identity();  // misalignment T
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();   // diagonal of K, SI per input unit
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();    // b, input unit
  // The angles of T in the paper's order: accelerometer α_yz, α_zy, α_zx; gyroscope
  // γ_yz, γ_zy, γ_xz, γ_zx, γ_xy, γ_yx (radians).
  std::vector<double> misalignment;
  std::vector<double> misalignment_std_error;
  std::optional<Eigen::Vector3d> scale_std_error, bias_std_error;
  double residual_rms = 0;  // m/s² (accelerometer) or rad (gyroscope)
  Correction correction;    // x = C (r − offset): C = T K, offset = b
};

struct MultiPositionCalibration {
  TedaldiTriad accelerometer, gyroscope;
  std::vector<StaticInterval> intervals;  // those used, in time order
  int distinct_orientations = 0;
  double threshold_multiple = 0;  // of the initial static variance, chosen by residual
  double init_variance_norm = 0;  // ‖(σ²x, σ²y, σ²z)‖ of the accelerometer, input unit²
  double gravity_m_s2 = 0;
  bool accel_in_si = false, gyro_in_si = false;  // the options': else ADC counts

  // The unit of each model's input: "m/s2" and "rad/s", or "counts".
  std::string accel_unit() const { return accel_in_si ? "m/s2" : "counts"; }
  std::string gyro_unit() const { return gyro_in_si ? "rad/s" : "counts"; }
};

// Errors: a recording shorter than the initial static period plus a pose, an
// initial period that is not still, a recording that never stops moving, fewer
// than min_intervals distinct orientations (each message says which and why),
// gyroscope samples that do not cover the accelerometer's time span, and a fitted
// scale that contradicts a declared SI unit.
Result<MultiPositionCalibration> CalibrateMultiPosition(const TriaxialSeries& accel,
                                                        const TriaxialSeries& gyro,
                                                        const MultiPositionOptions& options);

}  // namespace imucal
