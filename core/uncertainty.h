// Uncertainty budgets of a six-position and of a rate-table calibration (JCGM
// 100:2008, the GUM): the standard uncertainty each named contribution gives every
// reported parameter, combined in quadrature, and expanded with a coverage factor
// k = 2 (about 95 % coverage for a normal distribution).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/rate_table.h"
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
  // fixture's face errors and the plate's level, degrees. On a rate table: of each
  // mounting's axis against the table's axis.
  double fixture_deg = 0.05;
  // Rate table: relative standard uncertainty of the rates the table turns at
  // (one error common to every step), ppm: ±0.01 % taken as rectangular, 100/√3.
  double reference_rate_ppm = 57.735;
  // Bounds of the biases' temperature coefficients (a datasheet's), per °C; with
  // the poses' temperatures they give the temperature contribution.
  std::optional<double> accel_bias_tempco_m_s2_per_c;
  std::optional<double> gyro_bias_tempco_rad_s_per_c;
  // Six-position: bound of the gyroscope's misalignment (each off-diagonal of M,
  // rectangular), which six poses cannot estimate; a datasheet's alignment and
  // non-orthogonality, about 0.1 deg for a factory-calibrated MEMS IMU. mrad.
  double gyro_misalignment_mrad = 2;

  static constexpr Bounds kGravityUncertaintyBounds{0, 0.1};
  static constexpr Bounds kFixtureBounds{0, 5};
  static constexpr Bounds kReferenceRateBounds{0, 10000};
  static constexpr Bounds kGyroMisalignmentBounds{0, 50};
  // Each within its bounds, under its form field's name (gravity_uncertainty_m_s2,
  // fixture_uncertainty_deg, reference_rate_uncertainty_ppm, gyro_misalignment_mrad).
  Status Check() const;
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
  std::optional<Eigen::Matrix3d> misalignment;     // rad, when it is (rate table)
};

struct UncertaintyContribution {
  // "noise", "gravity", "fixture", "temperature", "reference_rate", "in_run_drift",
  // "gyro_misalignment"
  std::string source;
  std::string basis;   // what was assumed, in words
  bool evaluated = true;  // false: listed with the reason, counted as zero
  std::optional<AccelUncertainty> accelerometer;  // when the method calibrates it
  GyroUncertainty gyroscope;
};

struct UncertaintyBudget {
  double coverage_factor = kCoverageFactor;
  std::vector<UncertaintyContribution> contributions;
  std::optional<AccelUncertainty> accelerometer;  // combined standard uncertainties
  GyroUncertainty gyroscope;
};

// The budget of a standard-mode (least-squares) calibration. Each estimate is
// linear in the pose means, [I + M | b] = U W, so a pose's error δu moves it by
// δu W[p,:]: the noise of the means (their standard errors), a pose tilted by θ
// about a horizontal axis a (δu = g θ (I + M) e_a), a bias that follows the pose's
// temperature away from the run's mean. Gravity scales I + M by 1/g. The
// gyroscope's bias is the up/down mean, where the Earth rate cancels; a tilt lets
// in Ω cos φ θ. Two more follow from the bias being the test's mean bias:
// - in_run_drift: a bias random walk (each pose's K², pooled per channel) moves
//   the poses' means apart; an estimate c·ū then errs by Σ c_p d_p, d_p the walk's
//   mean over pose p less its mean over the test, whose variance K² cᵀCc follows
//   from when the poses were recorded (Brownian means: C_pq = the earlier pose's
//   mid time, C_pp = its start + T/3). The poses' own clock places them when the
//   six share one (SampleTimeFine counts on between recordings: no two overlap,
//   none starts more than kMaxPoseGap_s after the one before); else the order of
//   six poses kUntimedPoseGap_s apart that gives the largest value.
// - gyro_misalignment: the up/down mean of axis k keeps Σ_j m_kj (h_j⁺ + h_j⁻)/2,
//   h the horizontal Earth rate the other axes read in those poses (measured, and
//   at most Ω cos φ); m within ±gyro_misalignment_mrad.
// kInvalidInput for a seed-mode calibration (it reproduces the report, which
// states none) and for poses without standard errors (summaries sent without std
// and samples): no budget can be stated then.
inline constexpr double kUntimedPoseGap_s = 60;
inline constexpr double kMaxPoseGap_s = 3600;
Result<UncertaintyBudget> SixPositionUncertainty(const SixPositionCalibration& calibration,
                                                 const UncertaintyInputs& inputs);

// The budget of a rate table's full model (gyroscope bias, scale factors and
// misalignment). The fit is linear in the steps' means, so each contribution is
// the change of the refit when every turning step's means move as the
// contribution moves them (GUM 5.1.3, sensitivities by refitting): the table's
// rates off by a common u_r (δω̃ = (I + M) e_i ω_table u_r); a mounting tilted by
// u_θ about either of its axis's perpendiculars (δω̃ = (I + M) e_a ω u_θ, each
// mounting, i.e. steps with the same axis up, and each perpendicular independent);
// a bias following the steps' temperatures; the noise of the means (the fit's
// standard errors); and in_run_drift, a bias random walk through the session
// (issue 29), when the steps' own clock places them: the covariance of the steps'
// walk means as for six positions, its K² per channel from the steps' scatter
// about the fit beyond their standard errors (method of moments on χ²). Without
// one clock the noise's rows are scaled by their Birge ratios instead.
// kInvalidInput without a full model or without the steps' standard errors.
Result<UncertaintyBudget> RateTableUncertainty(const std::vector<RateStep>& steps,
                                               const RateTableOptions& options,
                                               const RateTableCalibration& calibration,
                                               const UncertaintyInputs& inputs);

}  // namespace imucal
