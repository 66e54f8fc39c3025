// Run-to-run statistics over a device's runs: the seed's consecutive differences,
// repeatability (1σ), largest change, linear drift per day, and tolerance flags.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/status.h"

namespace imucal {

// The parameters of one accepted run, SI units.
struct RunParameters {
  std::string run_id;
  std::optional<double> recorded_at_unix_s;  // needed for drift per day
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();          // m/s²
  Eigen::Vector3d accel_scale_factor = Eigen::Vector3d::Zero();  // dimensionless
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();           // rad/s
  std::optional<Eigen::Vector3d> gyro_scale_factor;              // when observable
  std::optional<double> temperature_c;  // the run's mean temperature, when its files had one
};

// A run is flagged when a parameter is farther than its tolerance from the median
// of the device's other runs (robust to one bad run among them). Defaults suit a
// MEMS IMU.
struct DriftOptions {
  double accel_bias_tolerance_m_s2 = 0.02;   // about 2 mg
  double accel_scale_factor_tolerance = 0.002;  // 2000 ppm
  double gyro_bias_tolerance_rad_s = 0.002;  // about 0.1 deg/s
  double gyro_scale_factor_tolerance = 0.01;
};

struct RunDifference {  // parameters of to_run minus those of from_run
  std::string from_run, to_run;
  Eigen::Vector3d accel_bias, accel_scale_factor, gyro_bias;
  std::optional<Eigen::Vector3d> gyro_scale_factor;
};

struct ParameterStats {  // per axis
  Eigen::Vector3d mean;
  Eigen::Vector3d std;                 // sample standard deviation: repeatability, 1σ
  Eigen::Vector3d max_abs_difference;  // largest |Δ| between consecutive runs
  std::optional<Eigen::Vector3d> drift_per_day;  // least-squares slope over recorded_at
};

struct RunFlag {
  std::string run_id;
  std::string parameter;  // "accelerometer.bias", ...
  int axis = 0;
  double deviation = 0;   // from the median of the other runs
  double tolerance = 0;
};

struct RunToRun {
  std::vector<std::string> run_ids;  // in the order used: recorded_at, else as given
  std::vector<RunDifference> differences;
  ParameterStats accel_bias, accel_scale_factor, gyro_bias;
  std::optional<ParameterStats> gyro_scale_factor;  // only when every run has one
  std::vector<RunFlag> flags;
};

// Needs at least two runs. Runs are ordered by recorded_at when every run has
// one, else kept in the given order.
Result<RunToRun> ComputeRunToRun(std::vector<RunParameters> runs, const DriftOptions& options);

}  // namespace imucal
