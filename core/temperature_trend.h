// A device's biases and scale factors against the temperature each of its runs
// was recorded at, and how much of their run-to-run spread temperature explains.
// Runs are few (a lab repeats a six-position test a handful of times), so across
// runs a straight line per parameter and axis is what the data resolve; a thermal
// run's polynomial (core/thermal.h) describes the curve within one warm-up.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/run_to_run.h"
#include "core/status.h"
#include "core/thermal.h"

namespace imucal {

// One parameter's straight line p = p̄ + slope (T − T̄) across runs, per axis.
struct TemperatureLine {
  Eigen::Vector3d at_mean_temperature = Eigen::Vector3d::Zero();  // p̄
  Eigen::Vector3d slope_per_c = Eigen::Vector3d::Zero();
  Eigen::Vector3d slope_std_error = Eigen::Vector3d::Zero();  // from the residual scatter
  // 1 − Σ residual² / Σ (p − p̄)²: the share of the spread across runs the line
  // explains (R²); 0 for an axis that does not vary.
  Eigen::Vector3d explained_fraction = Eigen::Vector3d::Zero();
};

struct TemperatureTrend {
  std::size_t runs = 0;
  double mean_temperature_c = 0;
  std::array<double, 2> temperature_range_c = {0, 0};
  TemperatureLine accel_bias, accel_scale_factor, gyro_bias;
};

// The runs with a temperature_c; kInvalidInput unless they span at least three
// temperatures 1 °C or more apart (two points fit any line exactly).
Result<TemperatureTrend> FitTemperatureTrend(const std::vector<RunParameters>& runs);

// What a thermal model explains of the biases' spread across runs: the biases with
// its Δb at each run's temperature removed, their standard deviation, and the
// share of the variance removed, 1 − var(b − Δb(T)) / var(b) (negative when the
// model adds spread). Runs without a temperature_c are left out; needs two.
struct ExplainedSpread {
  std::size_t runs = 0;
  Eigen::Vector3d accel_bias_std_after = Eigen::Vector3d::Zero();  // m/s²
  Eigen::Vector3d gyro_bias_std_after = Eigen::Vector3d::Zero();   // rad/s
  Eigen::Vector3d accel_bias_fraction = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_fraction = Eigen::Vector3d::Zero();
};
Result<ExplainedSpread> ExplainSpread(const std::vector<RunParameters>& runs,
                                      const ThermalModel& accel, const ThermalModel& gyro);

}  // namespace imucal
