// Bias against temperature from a still recording whose temperature changes.
#include "core/thermal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Dense>

#include "core/messages.h"
#include "core/units.h"

namespace imucal {
namespace {

using text::Format;

// The still samples: time, the six channels and the smoothed temperature with its
// rate, samples with a missing value left out.
struct Samples {
  std::vector<double> t, temperature, rate;  // s, °C, °C/s
  std::array<std::vector<double>, kChannelCount> channels;
  double dt = 0;
};

// Centred moving average over `half` samples each side (fewer at the ends).
std::vector<double> Smoothed(const std::vector<double>& v, std::size_t half) {
  std::vector<double> prefix(v.size() + 1, 0);
  for (std::size_t i = 0; i < v.size(); ++i) prefix[i + 1] = prefix[i] + v[i];
  std::vector<double> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::size_t lo = i >= half ? i - half : 0;
    const std::size_t hi = std::min(v.size(), i + half + 1);
    out[i] = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
  }
  return out;
}

Result<Samples> StillSamples(const Recording& r, const ThermalOptions& o) {
  const std::string& file = r.source;
  if (r.temperature_c.empty()) {
    return Status::InvalidInput(file + ": no temperature column (an Xsens export's Temperature, or a "
                                "CSV column named temperature): a thermal run needs the IMU's temperature");
  }
  if (r.time_s.empty() && !r.update_rate_hz) {
    return Status::InvalidInput(file + ": " + r.no_times() + " (SampleTimeFine or time) and no Update "
                                "Rate in the header: the temperature's rate cannot be known");
  }
  Samples s;
  for (std::size_t i = 0; i < r.size(); ++i) {
    bool missing = !std::isfinite(r.temperature_c[i]);
    for (int c = 0; c < kChannelCount; ++c) missing = missing || !std::isfinite(r.channels[c][i]);
    if (missing) continue;
    const double temperature = r.temperature_c[i];
    const double t = r.time_s.empty() ? static_cast<double>(i) / *r.update_rate_hz : r.time_s[i];
    if (temperature < o.min_plausible_c || temperature > o.max_plausible_c) {
      return Status::InvalidInput(file + ": sample " + std::to_string(i + 1) + " (t = " +
                                  Format("%.1f", t - (r.time_s.empty() ? 0 : r.time_s[0])) +
                                  " s): temperature " + Format("%g", temperature) +
                                  " °C is not plausible for an IMU (outside " +
                                  Format("%g", o.min_plausible_c) + ".." + Format("%g", o.max_plausible_c) + " °C)");
    }
    s.t.push_back(t);
    s.temperature.push_back(temperature);
    for (int c = 0; c < kChannelCount; ++c) s.channels[c].push_back(r.channels[c][i]);
  }
  if (s.t.size() < 100) {
    return Status::InvalidInput(file + ": " + std::to_string(s.t.size()) +
                                " complete samples; a thermal run needs minutes of them");
  }
  std::vector<double> steps;
  for (std::size_t i = 1; i < s.t.size(); i += std::max<std::size_t>(1, s.t.size() / 1000)) {
    steps.push_back(s.t[i] - s.t[i - 1]);
  }
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  s.dt = steps[steps.size() / 2];
  if (!(s.dt > 0)) return Status::InvalidInput(file + ": the time column does not increase");

  const std::size_t half = static_cast<std::size_t>(std::llround(o.smoothing_s / 2 / s.dt));
  s.temperature = Smoothed(s.temperature, half);
  const auto [lo, hi] = std::minmax_element(s.temperature.begin(), s.temperature.end());
  if (*hi == *lo) {
    return Status::InvalidInput(file + ": the temperature is constant at " + Format("%g", *lo) +
                                " °C: a thermal run needs it to change by " + Format("%g", o.min_range_c) +
                                " °C or more");
  }
  if (*hi - *lo < o.min_range_c) {
    return Status::InvalidInput(file + ": the temperature covers only " + Format("%.1f", *hi - *lo) +
                                " °C (" + Format("%.1f", *lo) + " to " + Format("%.1f", *hi) +
                                " °C); a thermal run needs " + Format("%g", o.min_range_c) + " °C or more");
  }
  s.rate.resize(s.t.size());
  const std::size_t n = s.t.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i >= half ? i - half : 0, b = std::min(n - 1, i + half);
    s.rate[i] = b > a ? (s.temperature[b] - s.temperature[a]) / (s.t[b] - s.t[a]) : 0;
  }

  // Still: the 1 s means of the specific force all in one direction, and those of
  // the rate against their own trend (the median of the minute around them, which
  // follows the slow thermal change of the bias).
  const std::size_t w = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(1 / s.dt)));
  const std::size_t windows = n / w;
  std::vector<Eigen::Matrix<double, 6, 1>> means(windows);
  for (std::size_t k = 0; k < windows; ++k) {
    means[k].setZero();
    for (std::size_t i = k * w; i < (k + 1) * w; ++i) {
      for (int c = 0; c < kChannelCount; ++c) means[k][c] += s.channels[c][i];
    }
    means[k] /= static_cast<double>(w);
  }
  // The gravity direction held: the component-wise median of the first minute's
  // 1 s means (the thermal change of the accelerometer's bias turns it by well
  // under a degree).
  Eigen::Vector3d held;
  std::vector<double> window;
  for (int c = 0; c < 3; ++c) {
    window.clear();
    for (std::size_t k = 0; k < std::min<std::size_t>(windows, 60); ++k) window.push_back(means[k][c]);
    std::nth_element(window.begin(), window.begin() + window.size() / 2, window.end());
    held[c] = window[window.size() / 2];
  }
  constexpr std::size_t kTrend = 30;
  for (std::size_t k = 0; k < windows; ++k) {
    const std::size_t a = k >= kTrend ? k - kTrend : 0, b = std::min(windows, k + kTrend + 1);
    Eigen::Vector3d trend;
    for (int c = 0; c < 3; ++c) {
      window.clear();
      for (std::size_t j = a; j < b; ++j) window.push_back(means[j][3 + c]);
      std::nth_element(window.begin(), window.begin() + window.size() / 2, window.end());
      trend[c] = window[window.size() / 2];
    }
    const Eigen::Vector3d f = means[k].head<3>();
    const double angle_deg = std::atan2(f.cross(held).norm(), f.dot(held)) / kRadPerDeg;
    const double rotation = (means[k].tail<3>() - trend).norm();
    if (angle_deg > o.max_motion_deg || rotation > o.max_rotation_rad_s) {
      return Status::InvalidInput(
          file + ": the IMU moved at t = " + Format("%.0f", s.t[k * w] - s.t[0]) + " s (" +
          (angle_deg > o.max_motion_deg
               ? "the gravity direction turned " + Format("%.1f", angle_deg) + "°, more than " +
                     Format("%g", o.max_motion_deg) + "°"
               : "a rate of " + Format("%.2f", rotation / kRadPerDeg) + " deg/s off its trend, more than " +
                     Format("%.2f", o.max_rotation_rad_s / kRadPerDeg) + " deg/s") +
          "): a thermal run is one still orientation throughout");
    }
  }
  return s;
}

// The samples averaged per temperature bin, the temperature lag-corrected by τ;
// `bin_of` (when given) gets each sample's bin, or -1 for a bin too short to count.
std::vector<ThermalBin> Bins(const Samples& s, double lag_s, const ThermalOptions& o,
                             std::vector<int>* bin_of = nullptr) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::vector<double> temperature(s.t.size());
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    temperature[i] = s.temperature[i] + lag_s * s.rate[i];
    lo = std::min(lo, temperature[i]);
    hi = std::max(hi, temperature[i]);
  }
  const std::size_t count = static_cast<std::size_t>((hi - lo) / o.bin_width_c) + 1;
  const auto index = [&](std::size_t i) {
    return std::min(count - 1, static_cast<std::size_t>((temperature[i] - lo) / o.bin_width_c));
  };
  std::vector<double> sum_t(count, 0);
  std::vector<Eigen::Matrix<double, 6, 1>> sum(count, Eigen::Matrix<double, 6, 1>::Zero());
  std::vector<std::size_t> n(count, 0);
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const std::size_t b = index(i);
    sum_t[b] += temperature[i];
    for (int c = 0; c < kChannelCount; ++c) sum[b][c] += s.channels[c][i];
    ++n[b];
  }
  const std::size_t min_samples = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(o.min_bin_s / s.dt)));
  std::vector<ThermalBin> bins;
  std::vector<int> kept(count, -1);
  for (std::size_t b = 0; b < count; ++b) {
    if (n[b] < min_samples) continue;
    kept[b] = static_cast<int>(bins.size());
    const Eigen::Matrix<double, 6, 1> mean = sum[b] / static_cast<double>(n[b]);
    bins.push_back({sum_t[b] / static_cast<double>(n[b]), mean.head<3>(), mean.tail<3>(), n[b]});
  }
  if (bin_of) {
    bin_of->resize(s.t.size());
    for (std::size_t i = 0; i < s.t.size(); ++i) (*bin_of)[i] = kept[index(i)];
  }
  return bins;
}

// The covariance of the bin means that a unit random walk W(t) (W(0) = 0 at the
// first sample) gives: C_ab = mean over a's and b's samples of min(t_i, t_j).
// With 1 s windows k and S_a(k) the fraction of a's samples at or after window k,
// min(t_i, t_j) = Σ_k Δ_k [k ≤ both], so C = S diag(Δ) Sᵀ.
Eigen::MatrixXd RandomWalkCovariance(const Samples& s, const std::vector<int>& bin_of,
                                     const std::vector<ThermalBin>& bins) {
  const std::size_t windows = static_cast<std::size_t>((s.t.back() - s.t.front()) / 1.0) + 1;
  const Eigen::Index m = static_cast<Eigen::Index>(bins.size());
  Eigen::MatrixXd counts = Eigen::MatrixXd::Zero(m, static_cast<Eigen::Index>(windows));
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (bin_of[i] < 0) continue;
    counts(bin_of[i], static_cast<Eigen::Index>((s.t[i] - s.t.front()) / 1.0)) += 1;
  }
  for (Eigen::Index a = 0; a < m; ++a) counts.row(a) /= static_cast<double>(bins[static_cast<std::size_t>(a)].samples);
  Eigen::MatrixXd suffix = counts;
  for (Eigen::Index k = static_cast<Eigen::Index>(windows) - 2; k >= 0; --k) suffix.col(k) += suffix.col(k + 1);
  // Δ_k: 1 s per window, the first from the first sample to its window's middle.
  Eigen::VectorXd delta = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(windows));
  delta[0] = 0.5;
  return suffix * delta.asDiagonal() * suffix.transpose();
}

struct AxisFit {
  std::vector<double> coefficients, std_errors;  // c_1..c_n
  Eigen::MatrixXd covariance;                    // of c_1..c_n
  double rss = 0, rms = 0;
};

// y = a + Σ c_k (T − T_ref)^k by least squares over the bins, on a scaled
// temperature (x = (T − T_ref) / scale) for conditioning. The covariance: the
// residual scatter's, s² (XᵀX)⁻¹, plus (XᵀX)⁻¹ Xᵀ V X (XᵀX)⁻¹ for a known
// covariance V of the bin means (the random walk's), when given.
AxisFit FitAxis(const std::vector<double>& temperature, const std::vector<double>& y, int order,
                double reference_c, const Eigen::MatrixXd* extra = nullptr) {
  const Eigen::Index m = static_cast<Eigen::Index>(y.size());
  double scale = 0;
  for (double t : temperature) scale = std::max(scale, std::abs(t - reference_c));
  scale = std::max(scale, 1e-9);
  Eigen::MatrixXd x(m, order + 1);
  Eigen::VectorXd v(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double d = (temperature[static_cast<std::size_t>(i)] - reference_c) / scale;
    double p = 1;
    for (int k = 0; k <= order; ++k, p *= d) x(i, k) = p;
    v[i] = y[static_cast<std::size_t>(i)];
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x);
  const Eigen::VectorXd beta = qr.solve(v);
  const Eigen::VectorXd r = v - x * beta;
  AxisFit fit;
  fit.rss = r.squaredNorm();
  fit.rms = std::sqrt(fit.rss / static_cast<double>(m));
  const double s2 = fit.rss / static_cast<double>(m - order - 1);
  const Eigen::MatrixXd inverse = (x.transpose() * x).inverse();
  Eigen::MatrixXd cov = s2 * inverse;
  if (extra) cov += inverse * x.transpose() * (*extra) * x * inverse;
  Eigen::VectorXd unscale(order);
  for (int k = 1; k <= order; ++k) unscale[k - 1] = 1 / std::pow(scale, k);
  fit.covariance = unscale.asDiagonal() * cov.bottomRightCorner(order, order) * unscale.asDiagonal();
  for (int k = 1; k <= order; ++k) {
    fit.coefficients.push_back(beta[k] * unscale[k - 1]);
    fit.std_errors.push_back(std::sqrt(std::max(0.0, fit.covariance(k - 1, k - 1))));
  }
  return fit;
}

// One sensor's model from the bins: the given order, or the one of 1..5 with the
// smallest BIC (m ln(RSS/m) + p ln m, summed over the axes).
ThermalModel FitSensor(const std::vector<ThermalBin>& bins, bool gyro, std::optional<int> order,
                       double reference_c, const Eigen::MatrixXd* walk_covariance) {
  std::vector<double> temperature;
  std::array<std::vector<double>, 3> y;
  for (const ThermalBin& b : bins) {
    temperature.push_back(b.temperature_c);
    for (int a = 0; a < 3; ++a) y[a].push_back(gyro ? b.gyro_mean[a] : b.accel_mean[a]);
  }
  const double m = static_cast<double>(bins.size());
  ThermalModel best;
  double best_bic = std::numeric_limits<double>::infinity();
  const int max_order = std::min(5, static_cast<int>(bins.size()) - 3);
  for (int n = order.value_or(1); n <= (order ? *order : max_order); ++n) {
    ThermalModel model;
    model.order = n;
    model.reference_temperature_c = reference_c;
    model.temperature_range_c = {temperature.front(), temperature.back()};
    model.random_walk_included = walk_covariance != nullptr;
    double bic = 0;
    for (int a = 0; a < 3; ++a) {
      const AxisFit fit = FitAxis(temperature, y[a], n, reference_c, walk_covariance);
      model.coefficients[a] = fit.coefficients;
      model.coefficient_std_errors[a] = fit.std_errors;
      model.coefficient_covariance[a] = fit.covariance;
      model.residual_rms[a] = fit.rms;
      bic += m * std::log(std::max(fit.rss, 1e-300) / m) + (n + 1) * std::log(m);
    }
    if (bic < best_bic) {
      best_bic = bic;
      best = std::move(model);
    }
  }
  return best;
}

// The fit's residual summed over the six channels, each relative to its own at
// τ = 0: what τ is chosen to minimise.
double LagObjective(const Samples& s, double lag_s, int order, const ThermalOptions& o,
                    const std::array<double, 6>& baseline) {
  const std::vector<ThermalBin> bins = Bins(s, lag_s, o);
  if (static_cast<int>(bins.size()) < order + 3) return std::numeric_limits<double>::infinity();
  std::vector<double> temperature;
  for (const ThermalBin& b : bins) temperature.push_back(b.temperature_c);
  const double reference = (temperature.front() + temperature.back()) / 2;
  double total = 0;
  for (int c = 0; c < kChannelCount; ++c) {
    std::vector<double> y;
    for (const ThermalBin& b : bins) y.push_back(c < 3 ? b.accel_mean[c] : b.gyro_mean[c - 3]);
    const double rss = FitAxis(temperature, y, order, reference).rss;
    total += baseline[c] > 0 ? rss / baseline[c] : 0;
  }
  return total;
}

// Whether the smoothed temperature both rises and falls by `leg` or more.
bool HeatsAndCools(const std::vector<double>& temperature, double leg) {
  const auto [lo, hi] = std::minmax_element(temperature.begin(), temperature.end());
  const auto legs = [&](std::vector<double>::const_iterator turn) {
    const double before = *std::min_element(temperature.begin(), turn + 1);
    const double after = *std::min_element(turn, temperature.end());
    return std::min(*turn - before, *turn - after);
  };
  const auto legs_down = [&](std::vector<double>::const_iterator turn) {
    const double before = *std::max_element(temperature.begin(), turn + 1);
    const double after = *std::max_element(turn, temperature.end());
    return std::min(before - *turn, after - *turn);
  };
  return std::max(legs(hi), legs_down(lo)) >= leg;
}

}  // namespace

Eigen::Vector3d ThermalModel::ChangeStdError(double temperature_c) const {
  const double t = std::clamp(temperature_c, temperature_range_c[0], temperature_range_c[1]);
  Eigen::Vector3d se = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a) {
    const Eigen::Index n = static_cast<Eigen::Index>(coefficients[a].size());
    if (coefficient_covariance[a].rows() != n) continue;
    Eigen::VectorXd g(n);
    double p = 1;
    for (Eigen::Index k = 0; k < n; ++k) g[k] = p *= t - reference_temperature_c;
    se[a] = std::sqrt(std::max(0.0, g.dot(coefficient_covariance[a] * g)));
  }
  return se;
}

Eigen::Vector3d ThermalModel::Change(double temperature_c) const {
  const double t = std::clamp(temperature_c, temperature_range_c[0], temperature_range_c[1]);
  Eigen::Vector3d change = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a) {
    double p = 1;
    for (double c : coefficients[a]) {
      p *= t - reference_temperature_c;
      change[a] += c * p;
    }
  }
  return change;
}

Status RemoveThermalChange(const ThermalModel& accel, const ThermalModel& gyro,
                           double calibration_c, Recording* recording) {
  if (recording->temperature_c.size() != recording->size()) {
    return Status::InvalidInput(recording->source + ": no temperature column, and the "
                                "calibration has a thermal model: the correction needs each "
                                "sample's temperature");
  }
  const Eigen::Vector3d accel_at_cal = accel.Change(calibration_c), gyro_at_cal = gyro.Change(calibration_c);
  for (std::size_t i = 0; i < recording->size(); ++i) {
    const double t = recording->temperature_c[i];
    const Eigen::Vector3d da = accel.Change(t) - accel_at_cal, dg = gyro.Change(t) - gyro_at_cal;
    for (int a = 0; a < 3; ++a) {
      recording->channels[a][i] -= da[a];
      recording->channels[3 + a][i] -= dg[a];
    }
  }
  return Status::Ok();
}

Status ThermalOptions::Check() const {
  if (order && (*order < 1 || *order > 5)) {
    return Status::InvalidInput("field order: " + std::to_string(*order) +
                                " is not one of 1, 2, 3, 4, 5, auto")
        .At("/order");
  }
  for (const Status& s :
       {reference_temperature_c ? CheckBounds("reference_temperature_c", *reference_temperature_c,
                                              kReferenceTemperatureBounds)
                                : Status::Ok(),
        temperature_lag_s ? CheckBounds("temperature_lag_s", *temperature_lag_s, kTemperatureLagBounds)
                          : Status::Ok(),
        CheckBounds("bin_width_c", bin_width_c, kBinWidthBounds)}) {
    if (!s.ok()) return s;
  }
  return Status::Ok();
}

Result<ThermalCalibration> FitThermal(const Recording& recording, const ThermalOptions& options) {
  if (Status s = options.Check(); !s.ok()) return s;
  Result<Samples> samples = StillSamples(recording, options);
  if (!samples.ok()) return samples.status();
  const Samples& s = *samples;

  ThermalCalibration cal;
  cal.order_criterion = options.order ? "given" : "bic";
  cal.bin_width_c = options.bin_width_c;
  cal.smoothing_s = options.smoothing_s;
  cal.duration_s = s.t.back() - s.t.front();
  for (double r : s.rate) cal.max_rate_c_per_min = std::max(cal.max_rate_c_per_min, std::abs(r) * 60);
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a) {
    for (double v : s.channels[a]) f[a] += v;
  }
  cal.gravity_direction = f.normalized();

  const int lag_order = options.order.value_or(3);
  if (options.temperature_lag_s) {
    cal.temperature_lag_s = *options.temperature_lag_s;
    cal.lag_source = "given";
  } else if (HeatsAndCools(s.temperature, options.min_leg_c)) {
    // Golden-section search for τ in [0, 300] s.
    std::array<double, 6> baseline{};
    {
      const std::vector<ThermalBin> bins = Bins(s, 0, options);
      std::vector<double> temperature;
      for (const ThermalBin& b : bins) temperature.push_back(b.temperature_c);
      for (int c = 0; c < kChannelCount; ++c) {
        std::vector<double> y;
        for (const ThermalBin& b : bins) y.push_back(c < 3 ? b.accel_mean[c] : b.gyro_mean[c - 3]);
        baseline[c] = FitAxis(temperature, y, lag_order, (temperature.front() + temperature.back()) / 2).rss;
      }
    }
    const double golden = (std::sqrt(5.0) - 1) / 2;
    double a = 0, b = 300;
    double x1 = b - golden * (b - a), x2 = a + golden * (b - a);
    double f1 = LagObjective(s, x1, lag_order, options, baseline);
    double f2 = LagObjective(s, x2, lag_order, options, baseline);
    while (b - a > 0.1) {
      if (f1 < f2) {
        b = x2, x2 = x1, f2 = f1;
        x1 = b - golden * (b - a);
        f1 = LagObjective(s, x1, lag_order, options, baseline);
      } else {
        a = x1, x1 = x2, f1 = f2;
        x2 = a + golden * (b - a);
        f2 = LagObjective(s, x2, lag_order, options, baseline);
      }
    }
    cal.temperature_lag_s = (a + b) / 2;
    cal.lag_source = "estimated from heating and cooling";
  } else {
    cal.lag_source = "none";
  }

  std::vector<int> bin_of;
  cal.bins = Bins(s, cal.temperature_lag_s, options, &bin_of);
  const int needed = options.order.value_or(1) + 3;
  if (static_cast<int>(cal.bins.size()) < needed) {
    return Status::InvalidInput(recording.source + ": " + std::to_string(cal.bins.size()) +
                                " temperature bins of " + Format("%g", options.bin_width_c) +
                                " °C with " + Format("%g", options.min_bin_s) + " s of samples each; the fit needs " +
                                std::to_string(needed));
  }
  const double reference = options.reference_temperature_c.value_or(
      (cal.bins.front().temperature_c + cal.bins.back().temperature_c) / 2);
  std::optional<Eigen::MatrixXd> walk;
  if (options.accel_bias_walk || options.gyro_bias_walk) walk = RandomWalkCovariance(s, bin_of, cal.bins);
  const auto scaled = [&](std::optional<double> k) -> std::optional<Eigen::MatrixXd> {
    if (!k) return std::nullopt;
    return Eigen::MatrixXd((*k) * (*k) * *walk);
  };
  const std::optional<Eigen::MatrixXd> accel_walk = scaled(options.accel_bias_walk);
  const std::optional<Eigen::MatrixXd> gyro_walk = scaled(options.gyro_bias_walk);
  cal.accelerometer = FitSensor(cal.bins, false, options.order, reference, accel_walk ? &*accel_walk : nullptr);
  cal.gyroscope = FitSensor(cal.bins, true, options.order, reference, gyro_walk ? &*gyro_walk : nullptr);
  return cal;
}

}  // namespace imucal
