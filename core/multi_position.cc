// Tedaldi-Pretto-Menegatti multi-position calibration: static intervals by a
// variance threshold chosen by residual, the accelerometer fitted to |a| = g, the
// gyroscope fitted to carry each pose's gravity direction to the next one.
#include "core/multi_position.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "core/levenberg_marquardt.h"
#include "core/messages.h"
#include "core/units.h"

namespace imucal {
namespace {

using text::Format;

Eigen::Vector3d Sample(const TriaxialSeries& s, std::size_t i) {
  return {s.axes[0][i], s.axes[1][i], s.axes[2][i]};
}

// T of the accelerometer (3 angles) or of the gyroscope (6 angles).
Eigen::Matrix3d Misalignment(const double* a, bool gyro) {
  Eigen::Matrix3d t;
  if (!gyro) {
    t << 1, -a[0], a[1], 0, 1, -a[2], 0, 0, 1;
  } else {
    t << 1, -a[0], a[1], a[2], 1, -a[3], -a[4], a[5], 1;
  }
  return t;
}

// ‖(σ²x, σ²y, σ²z)‖ of samples [first, last).
double VarianceNorm(const TriaxialSeries& s, std::size_t first, std::size_t last) {
  Eigen::Vector3d var;
  for (int a = 0; a < 3; ++a) {
    double sum = 0, sum2 = 0;
    for (std::size_t i = first; i < last; ++i) sum += s.axes[a][i];
    const double mean = sum / (last - first);
    for (std::size_t i = first; i < last; ++i) sum2 += (s.axes[a][i] - mean) * (s.axes[a][i] - mean);
    var[a] = sum2 / (last - first);
  }
  return var.norm();
}

// ς(t): the variance norm over a centred window of each sample (O(N) by prefix
// sums, shifted by the first sample for precision).
std::vector<double> SlidingVarianceNorm(const TriaxialSeries& s, std::size_t half) {
  const std::size_t n = s.size();
  std::array<std::vector<double>, 3> s1, s2;
  for (int a = 0; a < 3; ++a) {
    s1[a].assign(n + 1, 0);
    s2[a].assign(n + 1, 0);
    const double shift = s.axes[a][0];
    for (std::size_t i = 0; i < n; ++i) {
      const double d = s.axes[a][i] - shift;
      s1[a][i + 1] = s1[a][i] + d;
      s2[a][i + 1] = s2[a][i] + d * d;
    }
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i > half ? i - half : 0, hi = std::min(n, i + half + 1);
    const double k = static_cast<double>(hi - lo);
    Eigen::Vector3d var;
    for (int a = 0; a < 3; ++a) {
      const double m = (s1[a][hi] - s1[a][lo]) / k;
      var[a] = std::max(0.0, (s2[a][hi] - s2[a][lo]) / k - m * m);
    }
    out[i] = var.norm();
  }
  return out;
}

// Runs of static samples (ς < threshold) at least `min_samples` long.
std::vector<StaticInterval> Intervals(const TriaxialSeries& s, const std::vector<double>& sigma,
                                      double threshold, std::size_t min_samples) {
  std::vector<StaticInterval> out;
  std::size_t i = 0;
  while (i < sigma.size()) {
    if (sigma[i] >= threshold) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < sigma.size() && sigma[j] < threshold) ++j;
    if (j - i >= min_samples) {
      StaticInterval interval;
      interval.first = i;
      interval.last = j;
      interval.start_s = s.time_s[i];
      interval.end_s = s.time_s[j - 1];
      for (std::size_t k = i; k < j; ++k) interval.accel_mean_raw += Sample(s, k);
      interval.accel_mean_raw /= static_cast<double>(j - i);
      out.push_back(interval);
    }
    i = j;
  }
  return out;
}

// Orientations at least `deg` apart, by the directions of the centred means.
int DistinctOrientations(const std::vector<StaticInterval>& intervals,
                         const Eigen::Vector3d& centre, double deg) {
  std::vector<Eigen::Vector3d> seen;
  for (const StaticInterval& s : intervals) {
    const Eigen::Vector3d u = (s.accel_mean_raw - centre).normalized();
    const bool known = std::any_of(seen.begin(), seen.end(), [&](const Eigen::Vector3d& v) {
      return std::acos(std::clamp(u.dot(v), -1.0, 1.0)) < deg * kRadPerDeg;
    });
    if (!known) seen.push_back(u);
  }
  return static_cast<int>(seen.size());
}

// The data's own first guess: per axis, the interval means span about ±g around
// the bias.
Eigen::VectorXd AccelStart(const std::vector<StaticInterval>& intervals, double g) {
  Eigen::Vector3d lo = intervals[0].accel_mean_raw, hi = lo;
  for (const StaticInterval& s : intervals) {
    lo = lo.cwiseMin(s.accel_mean_raw);
    hi = hi.cwiseMax(s.accel_mean_raw);
  }
  Eigen::VectorXd p = Eigen::VectorXd::Zero(9);
  for (int a = 0; a < 3; ++a) {
    p[3 + a] = hi[a] > lo[a] ? 2 * g / (hi[a] - lo[a]) : 1;
    p[6 + a] = (hi[a] + lo[a]) / 2;
  }
  return p;
}

Eigen::Vector3d ApplyAccel(const Eigen::VectorXd& p, const Eigen::Vector3d& raw) {
  return Misalignment(p.data(), false) * (p.segment<3>(3).asDiagonal() * (raw - p.segment<3>(6)));
}

struct AccelFit {
  LeastSquaresFit fit;
  double rms = 0;
};

AccelFit FitAccel(const std::vector<StaticInterval>& intervals, double g) {
  const auto residuals = [&](const Eigen::VectorXd& p) {
    Eigen::VectorXd r(intervals.size());
    for (std::size_t k = 0; k < intervals.size(); ++k) {
      r[k] = g - ApplyAccel(p, intervals[k].accel_mean_raw).norm();
    }
    return r;
  };
  const Eigen::VectorXd start = AccelStart(intervals, g);
  Eigen::VectorXd floor(9);
  floor << 1e-3, 1e-3, 1e-3, start.segment<3>(3).cwiseAbs(), start.segment<3>(3).cwiseAbs().cwiseInverse();
  AccelFit out;
  out.fit = LevenbergMarquardt(residuals, start, floor);
  out.rms = std::sqrt(out.fit.residual.squaredNorm() / intervals.size());
  return out;
}

// The gyroscope samples between two static intervals, centred on the bias.
struct Motion {
  std::vector<Eigen::Vector3d> rate_raw;  // r − b
  std::vector<double> dt_s;
};

Eigen::Vector3d ApplyGyro(const Eigen::VectorXd& p, const Eigen::Vector3d& centred) {
  return Misalignment(p.data(), true) * (p.segment<3>(6).asDiagonal() * centred);
}

// u_{k+1} − R⁻¹ u_k for each transition, R the rotation the corrected rates
// integrate to.
Eigen::VectorXd GyroResiduals(const Eigen::VectorXd& p, const std::vector<Motion>& motions,
                              const std::vector<Eigen::Vector3d>& up) {
  Eigen::VectorXd r(3 * motions.size());
  for (std::size_t k = 0; k < motions.size(); ++k) {
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    for (std::size_t i = 0; i < motions[k].rate_raw.size(); ++i) {
      const Eigen::Vector3d w = ApplyGyro(p, motions[k].rate_raw[i]) * motions[k].dt_s[i];
      const double angle = w.norm();
      if (angle > 0) q = q * Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle));
    }
    r.segment<3>(3 * k) = up[k + 1] - q.conjugate() * up[k];
  }
  return r;
}

std::vector<double> StdErrors(const LeastSquaresFit& fit) {
  const Eigen::MatrixXd cov = fit.Covariance();
  std::vector<double> se;
  for (int i = 0; i < cov.rows(); ++i) se.push_back(std::sqrt(std::max(0.0, cov(i, i))));
  return se;
}

}  // namespace

Status MultiPositionOptions::Check() const {
  if (Status s = CheckBounds("gravity_m_s2", gravity_m_s2, kGravityBounds); !s.ok()) return s;
  return CheckBounds("init_static_s", init_static_s, kInitStaticBounds);
}

Result<MultiPositionCalibration> CalibrateMultiPosition(const TriaxialSeries& accel,
                                                        const TriaxialSeries& gyro,
                                                        const MultiPositionOptions& options) {
  if (Status s = options.Check(); !s.ok()) return s;
  if (accel.size() < 100 || gyro.size() < 100) {
    return Status::InvalidInput("a multi-position recording needs at least 100 samples of each "
                                "sensor");
  }
  const double t0 = accel.time_s.front();
  const double dt = (accel.time_s.back() - t0) / (accel.size() - 1);
  if (!(dt > 0)) return Status::InvalidInput(accel.source + ": the time column does not increase");
  const auto init_end = static_cast<std::size_t>(
      std::lower_bound(accel.time_s.begin(), accel.time_s.end(), t0 + options.init_static_s) -
      accel.time_s.begin());
  if (init_end < 10 || init_end >= accel.size()) {
    return Status::InvalidInput(accel.source + Format(": the recording (%.1f s) must start with "
                                                      "the initial static period of %.1f s "
                                                      "(--init-static-s) and go on after it",
                                                      accel.time_s.back() - t0,
                                                      options.init_static_s));
  }
  // The initial period must be one still pose: its two halves point the same way.
  {
    Eigen::Vector3d first = Eigen::Vector3d::Zero(), second = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < init_end; ++i) (i < init_end / 2 ? first : second) += Sample(accel, i);
    first /= static_cast<double>(init_end / 2);
    second /= static_cast<double>(init_end - init_end / 2);
    const double init_var = VarianceNorm(accel, 0, init_end);
    const double spread = (first - second).norm();
    if (spread > 0.1 * first.norm() || !(init_var > 0)) {
      return Status::InvalidInput(accel.source + Format(": the IMU is not still during the first "
                                                        "%.1f s (the initial static period, "
                                                        "--init-static-s): its mean changes by "
                                                        "%.3g between the halves",
                                                        options.init_static_s, spread));
    }
  }
  MultiPositionCalibration out;
  out.gravity_m_s2 = options.gravity_m_s2;
  out.accel_in_si = options.accel_in_si;
  out.gyro_in_si = options.gyro_in_si;
  out.init_variance_norm = VarianceNorm(accel, 0, init_end);
  const auto half = static_cast<std::size_t>(std::max(1.0, std::round(options.window_s / dt / 2)));
  const std::vector<double> sigma = SlidingVarianceNorm(accel, half);
  const auto min_samples = static_cast<std::size_t>(std::ceil(options.min_interval_s / dt));

  // The threshold multiple with the lowest accelerometer residual (the paper's
  // choice), among those that find enough distinct orientations. From 2, as imu_tk:
  // at 1 the windowed variance of a still IMU crosses the threshold half the time.
  std::optional<AccelFit> best;
  std::vector<StaticInterval> best_intervals;
  int most_distinct = 0, longest_count = 0;
  for (int multiple = 2; multiple <= 10; ++multiple) {
    std::vector<StaticInterval> intervals =
        Intervals(accel, sigma, multiple * out.init_variance_norm, min_samples);
    longest_count = std::max(longest_count, static_cast<int>(intervals.size()));
    if (intervals.size() < 2) continue;
    const Eigen::VectorXd guess = AccelStart(intervals, options.gravity_m_s2);
    const int distinct = DistinctOrientations(intervals, guess.segment<3>(6), options.distinct_deg);
    most_distinct = std::max(most_distinct, distinct);
    if (distinct < options.min_intervals) continue;
    AccelFit fit = FitAccel(intervals, options.gravity_m_s2);
    if (!best || fit.rms < best->rms) {
      best = std::move(fit);
      best_intervals = std::move(intervals);
      out.threshold_multiple = multiple;
      out.distinct_orientations = distinct;
    }
  }
  if (!best) {
    if (longest_count < 2) {
      return Status::InvalidInput(accel.source + Format(
          ": after the initial period the IMU never holds still for %.1f s at any threshold up "
          "to 10 times the initial variance: the recording never stops moving",
          options.min_interval_s));
    }
    return Status::InvalidInput(accel.source + ": only " + std::to_string(most_distinct) +
                                " distinct orientations (" +
                                Format("%.0f deg apart", options.distinct_deg) +
                                ") held still for " + Format("%.1f s", options.min_interval_s) +
                                "; the method needs at least " +
                                std::to_string(options.min_intervals) +
                                ": hold the IMU still in more orientations");
  }
  const Eigen::VectorXd& pa = best->fit.parameters;
  const auto unit_check = [](const Eigen::Vector3d& scale, const char* sensor, const char* flag) {
    if ((scale.array() - 1).abs().maxCoeff() <= 0.2) return Status::Ok();
    return Status::InvalidInput(std::string("the ") + sensor + " readings do not match their " +
                                "unit: the fitted scale is " +
                                Format("%.4g, %.4g, %.4g", scale.x(), scale.y(), scale.z()) +
                                " per unit, not about 1 (raw ADC counts? give " + flag +
                                " counts)");
  };
  if (options.accel_in_si) {
    if (Status s = unit_check(pa.segment<3>(3), "accelerometer", "--accel-unit"); !s.ok()) return s;
  }
  TedaldiTriad& a = out.accelerometer;
  a.t = Misalignment(pa.data(), false);
  a.scale = pa.segment<3>(3);
  a.bias = pa.segment<3>(6);
  a.misalignment = {pa[0], pa[1], pa[2]};
  const std::vector<double> a_se = StdErrors(best->fit);
  a.misalignment_std_error = {a_se[0], a_se[1], a_se[2]};
  a.scale_std_error = Eigen::Vector3d(a_se[3], a_se[4], a_se[5]);
  a.bias_std_error = Eigen::Vector3d(a_se[6], a_se[7], a_se[8]);
  a.residual_rms = best->rms;
  a.correction.matrix = a.t * a.scale.asDiagonal();
  a.correction.offset = a.bias;
  for (std::size_t k = 0; k < best_intervals.size(); ++k) {
    best_intervals[k].gravity_residual_m_s2 = -best->fit.residual[static_cast<int>(k)];
  }

  // Gyroscope: the bias from the initial period, then T and K.
  if (gyro.time_s.front() > accel.time_s[best_intervals.front().last - 1] ||
      gyro.time_s.back() < best_intervals.back().start_s) {
    return Status::InvalidInput(gyro.source + ": the gyroscope samples do not cover the "
                                "accelerometer's static intervals");
  }
  const auto gyro_index = [&](double t) {
    return static_cast<std::size_t>(
        std::lower_bound(gyro.time_s.begin(), gyro.time_s.end(), t) - gyro.time_s.begin());
  };
  const std::size_t gyro_init_end = gyro_index(t0 + options.init_static_s);
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < gyro_init_end; ++i) gyro_bias += Sample(gyro, i);
  gyro_bias /= static_cast<double>(std::max<std::size_t>(1, gyro_init_end));
  Eigen::Vector3d gyro_bias_se = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < gyro_init_end; ++i) {
    gyro_bias_se += (Sample(gyro, i) - gyro_bias).cwiseAbs2();
  }
  gyro_bias_se = (gyro_bias_se / std::max<double>(1, gyro_init_end - 1.0)).cwiseSqrt() /
                 std::sqrt(std::max<double>(1, gyro_init_end));
  std::vector<Eigen::Vector3d> up;
  for (const StaticInterval& s : best_intervals) up.push_back(ApplyAccel(pa, s.accel_mean_raw).normalized());
  std::vector<Motion> motions;
  for (std::size_t k = 0; k + 1 < best_intervals.size(); ++k) {
    Motion m;
    const std::size_t from = gyro_index(best_intervals[k].end_s);
    const std::size_t to = gyro_index(best_intervals[k + 1].start_s);
    for (std::size_t i = from; i < to && i + 1 < gyro.size(); ++i) {
      m.rate_raw.push_back(Sample(gyro, i) - gyro_bias);
      m.dt_s.push_back(gyro.time_s[i + 1] - gyro.time_s[i]);
    }
    motions.push_back(std::move(m));
  }
  const auto residuals = [&](const Eigen::VectorXd& p) { return GyroResiduals(p, motions, up); };
  // The scale's first guess: the best common scale on a log grid from 1e-7 to 10
  // (SI per input unit: ADC counts, deg/s and rad/s all fall inside).
  Eigen::VectorXd start = Eigen::VectorXd::Zero(9);
  double best_cost = std::numeric_limits<double>::infinity();
  for (int step = 0; step <= 80; ++step) {
    Eigen::VectorXd p = Eigen::VectorXd::Zero(9);
    p.tail<3>().setConstant(std::pow(10.0, -7 + step / 10.0));
    const double cost = residuals(p).squaredNorm();
    if (cost < best_cost) {
      best_cost = cost;
      start = p;
    }
  }
  Eigen::VectorXd floor(9);
  floor << Eigen::VectorXd::Constant(6, 1e-3), start.tail<3>().cwiseAbs();
  const LeastSquaresFit gyro_fit = LevenbergMarquardt(residuals, start, floor);
  const Eigen::VectorXd& pg = gyro_fit.parameters;
  if (options.gyro_in_si) {
    if (Status s = unit_check(pg.tail<3>(), "gyroscope", "--gyro-unit"); !s.ok()) return s;
  }
  TedaldiTriad& g = out.gyroscope;
  g.t = Misalignment(pg.data(), true);
  g.scale = pg.tail<3>();
  g.bias = gyro_bias;
  g.bias_std_error = gyro_bias_se;  // σ/√n: white noise; slow drift would make it larger
  g.misalignment.assign(pg.data(), pg.data() + 6);
  const std::vector<double> g_se = StdErrors(gyro_fit);
  g.misalignment_std_error.assign(g_se.begin(), g_se.begin() + 6);
  g.scale_std_error = Eigen::Vector3d(g_se[6], g_se[7], g_se[8]);
  double sum_angle2 = 0;
  for (std::size_t k = 0; k < motions.size(); ++k) {
    // |u − v| for unit vectors is 2 sin(angle/2).
    const double chord = gyro_fit.residual.segment<3>(3 * k).norm();
    const double angle = 2 * std::asin(std::min(1.0, chord / 2));
    best_intervals[k + 1].gyro_residual_rad = angle;
    sum_angle2 += angle * angle;
  }
  g.residual_rms = motions.empty() ? 0 : std::sqrt(sum_angle2 / motions.size());
  g.correction.matrix = g.t * g.scale.asDiagonal();
  g.correction.offset = g.bias;
  out.intervals = std::move(best_intervals);
  return out;
}

}  // namespace imucal
