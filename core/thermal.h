// Thermal calibration: the change of each bias with temperature, from one recording
// of the IMU held still in one orientation while its temperature changes (a warm-up
// after a cold soak, or a chamber ramp), the form PX4 (TC_A*, TC_G*) and ArduPilot
// (INS_TCAL*) correct onboard.
//
// Model, per sensor and axis: Δb(T) = Σ_{k=1..n} c_k (T − T_ref)^k, in m/s² or
// rad/s, with no constant term: the bias at T_ref comes from a six-position,
// multi-position or rate-table run. Fitted by least squares on temperature bins:
// the samples are averaged per bin of `bin_width_c` of (smoothed, lag-corrected)
// temperature, with an intercept that absorbs gravity and the bias at T_ref, the
// bins weighted equally (a bin's mean is limited by the bias's slow wander, which
// more samples do not average away, and equal weights keep the plateau at the end
// of a warm-up, where most samples are, from outweighing the rest of the range).
// Standard errors from the bins' scatter about the fit, plus the bias random walk's
// share when its K is known.
//
// Thermal lag: the temperature reading may trail the sensing element's temperature;
// a first-order lag τ is undone as T + τ dT/dt. A recording that both heats and
// cools over `min_leg_c` each shows τ as hysteresis, and τ is then estimated (the
// one minimising the fit's residual); a monotonic warm-up cannot separate τ from
// the curve, so a given τ (a datasheet figure, or one estimated from an up-down run)
// is applied, else none, and the largest heating rate says how much a lag would
// shift the curve (τ · rate).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/option_bounds.h"
#include "core/recording.h"
#include "core/status.h"

namespace imucal {

struct ThermalOptions {
  static constexpr Bounds kReferenceTemperatureBounds{-60, 130};
  static constexpr Bounds kTemperatureLagBounds{0, 3600};
  static constexpr Bounds kBinWidthBounds{0.05, 5};
  std::optional<int> order = 3;  // 1..5; nullopt: chosen by BIC from 1 to 5
  std::optional<double> reference_temperature_c;  // default: the middle of the range covered
  double bin_width_c = 0.5;           // temperature bins the samples are averaged in
  double smoothing_s = 10;            // centred moving average of the temperature reading
  std::optional<double> temperature_lag_s;  // τ of the reading; default: estimated or none
  double min_range_c = 10;            // the range the recording must cover
  double min_leg_c = 5;               // heating and cooling each, for τ to be estimated
  double min_bin_s = 2;               // a bin needs this long of samples to count
  double max_motion_deg = 2;          // largest change of the gravity direction (1 s means)
  double max_rotation_rad_s = 0.01;   // largest 1 s mean rate off the rate's own trend
  double min_plausible_c = -60, max_plausible_c = 130;
  // The sensors' bias random walk K (an Allan run's rate random walk: m/s²/√s and
  // rad/s/√s). A single warm-up cannot tell it from the thermal change (both are
  // smooth in time), so when given it is propagated into the standard errors;
  // without it they come from the bins' scatter alone.
  std::optional<double> accel_bias_walk, gyro_bias_walk;

  // order 1..5, reference_temperature_c, temperature_lag_s and bin_width_c within
  // their bounds.
  Status Check() const;
};

// One sensor's change with temperature, three axes.
struct ThermalModel {
  int order = 0;
  double reference_temperature_c = 0;
  std::array<double, 2> temperature_range_c = {0, 0};  // covered by the bins: min, max
  std::array<std::vector<double>, 3> coefficients;     // x, y, z: c_1..c_n, SI units per °C^k
  std::array<std::vector<double>, 3> coefficient_std_errors;
  std::array<Eigen::MatrixXd, 3> coefficient_covariance;  // n × n, of c_1..c_n
  bool random_walk_included = false;  // in the covariance (ThermalOptions)
  Eigen::Vector3d residual_rms = Eigen::Vector3d::Zero();  // of the bin means about the fit

  // Δb at `temperature_c`, clamped to the range covered (the model is not
  // extrapolated).
  Eigen::Vector3d Change(double temperature_c) const;
  // The standard error of Change, from the coefficients' covariance.
  Eigen::Vector3d ChangeStdError(double temperature_c) const;
};

// The samples of one temperature bin, for plots.
struct ThermalBin {
  double temperature_c = 0;  // mean (lag-corrected) temperature of the bin
  Eigen::Vector3d accel_mean = Eigen::Vector3d::Zero();  // m/s²
  Eigen::Vector3d gyro_mean = Eigen::Vector3d::Zero();   // rad/s
  std::size_t samples = 0;
};

struct ThermalCalibration {
  ThermalModel accelerometer, gyroscope;
  std::string order_criterion;  // "given", or "bic" (Bayesian information criterion)
  double bin_width_c = 0;
  double smoothing_s = 0;
  double temperature_lag_s = 0;
  std::string lag_source;        // "given", "estimated from heating and cooling", "none"
  double max_rate_c_per_min = 0; // largest rate of the smoothed temperature
  double duration_s = 0;
  Eigen::Vector3d gravity_direction = Eigen::Vector3d::Zero();  // mean specific force, unit
  std::vector<ThermalBin> bins;
};

// Removes the change of the biases since they were measured at `calibration_c`
// from every sample, Δb(T) − Δb(T_cal) at the sample's temperature reading (both
// clamped to the model's range), before a calibration's bias and matrix apply; a
// sample whose reading is missing becomes missing (NaN). kInvalidInput, naming the
// recording, when it has no temperature column.
Status RemoveThermalChange(const ThermalModel& accel, const ThermalModel& gyro,
                           double calibration_c, Recording* recording);

// Fits both sensors' models. kInvalidInput, naming `recording.source`: no
// temperature column, a temperature outside the plausible range (where), a range
// under min_range_c or a constant temperature, the IMU moved (when, and by how
// much), no time column and no update rate, too few bins for the order.
Result<ThermalCalibration> FitThermal(const Recording& recording, const ThermalOptions& options);

}  // namespace imucal
