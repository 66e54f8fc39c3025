// Uncertainty budget of a six-position calibration (JCGM 100:2008, the GUM): the
// standard uncertainty each named contribution gives every reported parameter,
// combined in quadrature, and expanded with a coverage factor k = 2 (about 95 %
// coverage for a normal distribution).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/six_position.h"
#include "core/status.h"

namespace imucal {

inline constexpr double kCoverageFactor = 2;

// What the lab states about its test; the defaults are what a machined cube on a
// levelled plate, and normal gravity without a survey, give.
struct UncertaintyInputs {
  // Standard uncertainty of the gravity the calibration used, m/s²; nullopt takes
  // the default of its source (kWgs84GravityUncertainty or kGivenGravityUncertainty).
  std::optional<double> gravity_m_s2;
  // Standard uncertainty of each pose's angle about each horizontal axis: the
  // fixture's face errors and the plate's level, degrees.
  double fixture_deg = 0.05;
  // Bounds of the biases' temperature coefficients (a datasheet's), per °C; with
  // the poses' temperatures they give the temperature contribution.
  std::optional<double> accel_bias_tempco_m_s2_per_c;
  std::optional<double> gyro_bias_tempco_rad_s_per_c;
};

// Normal gravity (WGS-84) misses the local anomaly and any error in the height:
// 50 mGal covers most sites below 1000 m. A given g is taken as measured to 1 mGal.
inline constexpr double kWgs84GravityUncertainty_m_s2 = 5e-4;
inline constexpr double kGivenGravityUncertainty_m_s2 = 1e-5;

// Standard uncertainties of the parameters a six-position run reports.
struct AccelUncertainty {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();          // m/s²
  Eigen::Vector3d scale_factor = Eigen::Vector3d::Zero();  // 1
  Eigen::Matrix3d misalignment = Eigen::Matrix3d::Zero();  // rad, diagonal zero
};
struct GyroUncertainty {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();  // rad/s
  std::optional<Eigen::Vector3d> scale_factor;     // when the scale factor is reported
};

struct UncertaintyContribution {
  std::string source;  // "noise", "gravity", "fixture", "temperature"
  std::string basis;   // what was assumed, in words
  bool evaluated = true;  // false: listed with the reason, counted as zero
  AccelUncertainty accelerometer;
  GyroUncertainty gyroscope;
};

struct UncertaintyBudget {
  double coverage_factor = kCoverageFactor;
  std::vector<UncertaintyContribution> contributions;
  AccelUncertainty accelerometer;  // combined standard uncertainties
  GyroUncertainty gyroscope;
};

// The budget of a standard-mode (least-squares) calibration. Each estimate is
// linear in the pose means, [I + M | b] = U W, so a pose's error δu moves it by
// δu W[p,:]: the noise of the means (their standard errors), a pose tilted by θ
// about a horizontal axis a (δu = g θ (I + M) e_a), a bias that follows the pose's
// temperature away from the run's mean. Gravity scales I + M by 1/g. The
// gyroscope's bias is the up/down mean, where the Earth rate cancels; a tilt lets
// in Ω cos φ θ. kInvalidInput for a seed-mode calibration (it reproduces the
// report, which states none) and for poses without standard errors (summaries
// sent without std and samples): no budget can be stated then.
Result<UncertaintyBudget> SixPositionUncertainty(const SixPositionCalibration& calibration,
                                                 const UncertaintyInputs& inputs);

}  // namespace imucal
