// Six-position static calibration (seed report, Algorithm 1; Titterton & Weston
// ch. 8; Groves §4.4), with the 12-parameter least-squares model u = (I + M) a + b.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/correction.h"
#include "core/option_bounds.h"
#include "core/orientation.h"
#include "core/position_summary.h"
#include "core/status.h"

namespace imucal {

// kStandard: imucal's method (DESIGN.md "The core", items 1-5).
// kSeed: the seed report's formulas and constants, to reproduce its numbers.
enum class Mode { kStandard, kSeed };
std::string_view Name(Mode mode);  // "standard", "seed"
Result<Mode> ParseMode(std::string_view name);

// The seed's constants (report, Appendix C).
inline constexpr double kSeedLatitude_deg = 52.239;
// "15.04/3600": the Earth rate in deg/s, which the seed subtracts from readings
// in rad/s. Kept as written in seed mode only.
inline constexpr double kSeedEarthRate = 15.04 / 3600;

struct SixPositionOptions {
  Mode mode = Mode::kStandard;
  double latitude_deg = kSeedLatitude_deg;  // geodetic, for gravity and Earth rate
  double height_m = 0;                      // above the WGS-84 ellipsoid
  std::optional<double> gravity_m_s2;       // measured local g; replaces WGS-84 (standard only)
  double max_tilt_deg = 5;                  // largest angle of a pose's up axis from vertical
  double max_gravity_error = 0.05;          // largest relative |f| − g of a pose (unit check)
  double min_gyro_scale_snr = 10;           // 2Ω sin φ / se(ω_up − ω_down) needed for S_g

  // The site within kLatitudeBounds, kHeightBounds, kGravityBounds; no measured
  // gravity in seed mode, which uses standard g.
  Status Check() const;
};

// The seed's per-axis formulas: b = (f_up + f_down)/2, S = (f_up − f_down − 2g)/(2g),
// and likewise for the gyroscope with 2Ω sin φ in place of 2g.
struct TwoPositionEstimate {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d scale_factor = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> bias_std_error;          // missing without input std errors
  std::optional<Eigen::Vector3d> scale_factor_std_error;
};

enum class AccelMethod { kLeastSquares, kTwoPosition };
std::string_view Name(AccelMethod method);  // "least_squares", "two_position"

struct AccelCalibration {
  AccelMethod method = AccelMethod::kLeastSquares;  // which estimate the fields below hold
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();          // b, m/s²
  Eigen::Vector3d scale_factor = Eigen::Vector3d::Zero();  // diagonal of M
  Eigen::Matrix3d misalignment = Eigen::Matrix3d::Zero();  // M with its diagonal zeroed
  std::optional<Eigen::Vector3d> bias_std_error;
  std::optional<Eigen::Vector3d> scale_factor_std_error;
  std::optional<Eigen::Matrix3d> misalignment_std_error;
  std::optional<double> residual_rms_m_s2;  // least squares only
  Correction correction;                    // C = (I + M)⁻¹, offset b
  TwoPositionEstimate two_position;         // always computed, for comparison
};

struct GyroCalibration {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();  // rad/s, two-position
  std::optional<Eigen::Vector3d> bias_std_error;
  // Standard mode: present only when observable. Seed mode: the seed's value always.
  std::optional<Eigen::Vector3d> scale_factor;
  std::optional<Eigen::Vector3d> scale_factor_std_error;
  bool scale_factor_observable = false;
  std::optional<Eigen::Vector3d> scale_factor_snr;  // 2Ω sin φ / se(ω_up − ω_down) per axis
  std::string scale_factor_note;                    // the verdict in words
  Correction correction;  // diag(1/(1 + S)) when observable, else identity; offset b
};

struct CalibratedPosition {
  PositionSummary summary;
  Orientation orientation;  // detected from the data
  double tilt_deg = 0;      // angle of the specific force from the up axis
  std::optional<Eigen::Vector3d> accel_residual_m_s2;  // u − (I + M) a − b, least squares
};

enum class GravitySource { kWgs84, kGiven, kSeed };
std::string_view Name(GravitySource source);  // "wgs84", "given", "seed"

struct SixPositionCalibration {
  Mode mode = Mode::kStandard;
  double latitude_deg = 0;
  double height_m = 0;
  double gravity_m_s2 = 0;
  GravitySource gravity_source = GravitySource::kWgs84;
  double earth_rate_up_rad_s = 0;  // Ω sin φ, what an up-pointing gyro axis senses
  AccelCalibration accelerometer;
  GyroCalibration gyroscope;
  std::vector<CalibratedPosition> positions;  // in the order +x, -x, +y, -y, +z, -z
  // The mean temperature of the poses that have one (the biases were measured at
  // it; a thermal model corrects from it), nullopt when none has.
  std::optional<double> temperature_c;
};

// Calibrates from six static poses given in any order. Each pose's orientation is
// detected from its mean specific force; each of ±x, ±y, ±z must appear once.
// Errors (kInvalidInput) name the file: a pose tilted past max_tilt_deg, a |f| far
// from g (wrong accel unit), a missing or repeated pose, a label the data
// contradicts, an option out of range.
Result<SixPositionCalibration> CalibrateSixPosition(std::vector<PositionSummary> positions,
                                                    const SixPositionOptions& options);

}  // namespace imucal
