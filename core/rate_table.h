// Gyroscope calibration on a single-axis rate table: recordings at known constant
// rates about each IMU axis, in both directions, at one or more rates.
//
// Model (DESIGN.md): ω̃ = (I + M) ω + b, with ω the true rate in the body frame.
// The table axis is vertical; a step names the IMU axis that points up along it and
// the commanded rate, positive counterclockwise seen from above (right-handed about
// up). The body then turns at (rate + Ω sin φ) about that axis: the vertical part of
// the Earth's rate adds to the table's, and its horizontal part turns with the
// table and averages out over whole turns (a residue of Ω cos φ / (2π · turns) for
// a recording that is not a whole number of turns).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/correction.h"
#include "core/option_bounds.h"
#include "core/orientation.h"
#include "core/position_summary.h"
#include "core/status.h"

namespace imucal {

struct RateStep {
  PositionSummary summary;  // the recording's gyro means (rad/s) and their std errors
  Orientation axis;         // the IMU axis pointing up along the table axis
  double rate_rad_s = 0;    // commanded table rate; 0 for a static step
};

struct RateTableOptions {
  double latitude_deg = 52.239;  // for the Earth's rate along the table axis
  // A step whose rate about its axis differs from the commanded one by more than
  // this fraction (plus 0.5 deg/s), or that turns about another axis, contradicts
  // its manifest entry and is refused.
  double max_rate_mismatch = 0.2;

  Status Check() const;  // latitude_deg within kLatitudeBounds
};

// The steps about one IMU axis: ω̃ᵢ = K ωᵢ + bᵢ, K = 1 + Sᵢ.
struct AxisRateCalibration {
  double bias_rad_s = 0;
  double scale_factor = 0;  // S, by least squares over every step of the axis
  std::optional<double> bias_std_error, scale_factor_std_error;
  // S and b from the ± pair at each commanded rate magnitude, smallest first.
  struct Pair {
    double rate_rad_s = 0;
    double scale_factor = 0, bias_rad_s = 0;
  };
  std::vector<Pair> pairs;
  // (K₊ − K₋) / mean K, ppm: needs a static step or a second rate to separate from
  // the bias; otherwise nullopt and the reason.
  std::optional<double> asymmetry_ppm;
  std::string asymmetry_reason;
  // Largest residual from the straight line, ppm of the largest rate: needs three
  // distinct rates; otherwise nullopt and the reason.
  std::optional<double> nonlinearity_ppm;
  std::string nonlinearity_reason;
};

struct RateTableStepResult {
  std::string file;
  Orientation axis;
  double rate_rad_s = 0;
  Eigen::Vector3d true_rate_rad_s = Eigen::Vector3d::Zero();  // table + Earth, body frame
  Eigen::Vector3d measured_rad_s = Eigen::Vector3d::Zero();
  // Of the full model, when there is one, for turning steps: a static step's
  // horizontal axes see the Earth's horizontal rate, which depends on its unknown
  // heading, so static steps serve the per-axis lines only.
  std::optional<Eigen::Vector3d> residual_rad_s;
};

struct RateTableCalibration {
  double earth_rate_up_rad_s = 0;  // Ω sin φ
  std::array<std::optional<AxisRateCalibration>, 3> axes;  // x, y, z; empty: no steps
  // The full model over all steps, when steps turn about all three axes.
  struct Full {
    Eigen::Vector3d bias = Eigen::Vector3d::Zero();          // b, rad/s
    Eigen::Vector3d scale_factor = Eigen::Vector3d::Zero();  // diagonal of M
    Eigen::Matrix3d misalignment = Eigen::Matrix3d::Zero();  // M with its diagonal zeroed
    std::optional<Eigen::Vector3d> bias_std_error, scale_factor_std_error;
    std::optional<Eigen::Matrix3d> misalignment_std_error;
    Correction correction;  // C = (I + M)⁻¹, offset b
  };
  std::optional<Full> full;
  std::string full_reason;  // why there is no full model
  std::vector<RateTableStepResult> steps;
};

// What SummarizePosition checks of a rate-table step: `base`'s outlier filter and
// sample count, none of the static-pose checks (the IMU turns).
SummaryOptions RateStepSummaryOptions(const SummaryOptions& base);

// Errors: no steps; a step that contradicts its axis or rate (named by file); an
// axis turned in one direction only.
Result<RateTableCalibration> CalibrateRateTable(const std::vector<RateStep>& steps,
                                                const RateTableOptions& options);

}  // namespace imucal
