// Rate-table gyroscope calibration: per-axis lines, ± pairs, and the full model.
#include "core/rate_table.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Dense>

#include "core/earth.h"
#include "core/messages.h"
#include "core/units.h"

namespace imucal {
namespace {

using text::Format;

constexpr double kDegPerRad = 1 / kRadPerDeg;

// Weighted least squares y ≈ A x with weights 1/σ²: x, and its covariance when
// every σ is known.
struct Fit {
  Eigen::VectorXd x;
  std::optional<Eigen::MatrixXd> covariance;
  Eigen::VectorXd residual;
};
Fit LeastSquares(const Eigen::MatrixXd& a, const Eigen::VectorXd& y,
                 const std::vector<std::optional<double>>& sigma) {
  const bool weighted = std::all_of(sigma.begin(), sigma.end(),
                                    [](const auto& s) { return s && *s > 0; });
  Eigen::VectorXd w = Eigen::VectorXd::Ones(y.size());
  if (weighted) {
    for (int i = 0; i < y.size(); ++i) w[i] = 1 / *sigma[i];
  }
  const Eigen::MatrixXd aw = w.asDiagonal() * a;
  Fit fit;
  fit.x = aw.colPivHouseholderQr().solve(w.asDiagonal() * y);
  fit.residual = y - a * fit.x;
  if (weighted) fit.covariance = (aw.transpose() * aw).inverse();
  return fit;
}

std::string Deg(double rad_s) { return Format("%.4g deg/s", rad_s * kDegPerRad); }

// Refuses a step whose data contradict its manifest entry.
Status CheckStep(const RateStep& step, const Eigen::Vector3d& truth,
                 const RateTableOptions& options) {
  const Eigen::Vector3d g = step.summary.gyro_mean();
  const int i = step.axis.axis;
  const double tolerance = options.max_rate_mismatch * std::abs(step.rate_rad_s) +
                           0.5 * kRadPerDeg;
  const std::string claim = "the manifest says " + Name(step.axis) + " up at " +
                            Deg(step.rate_rad_s);
  Eigen::Index turned;
  g.cwiseAbs().maxCoeff(&turned);
  if (turned != i && std::abs(g[turned]) > tolerance) {
    return Status::InvalidInput(step.summary.file + ": " + claim + ", but the IMU turned about " +
                                "its " + std::string(1, char('x' + turned)) + " axis at " +
                                Deg(g[turned]) + ": check the axis");
  }
  if (std::abs(g[i] - truth[i]) > tolerance) {
    if (step.rate_rad_s != 0 && std::abs(g[i] + truth[i]) <= tolerance) {
      return Status::InvalidInput(step.summary.file + ": " + claim + ", but the IMU turned " +
                                  "the other way (" + Deg(g[i] * step.axis.sign) + " about " +
                                  Name(step.axis) + "): check the axis sign or the rate's sign");
    }
    return Status::InvalidInput(step.summary.file + ": " + claim + ", but the IMU turned at " +
                                Deg(g[i] * step.axis.sign) + " about " + Name(step.axis) +
                                ": check the commanded rate");
  }
  for (int k = 0; k < 3; ++k) {
    if (k != i && std::abs(g[k]) > tolerance) {
      return Status::InvalidInput(step.summary.file + ": " + claim + ", but it also turned at " +
                                  Deg(g[k]) + " about its " + std::string(1, char('x' + k)) +
                                  " axis: is the IMU square on the table?");
    }
  }
  return Status::Ok();
}

std::optional<double> GyroStdError(const RateStep& step, int axis) {
  return step.summary.channels[3 + axis].std_error;
}

AxisRateCalibration CalibrateAxis(const std::vector<const RateStep*>& steps,
                                  const std::vector<double>& omega, int axis) {
  const int n = static_cast<int>(steps.size());
  Eigen::MatrixXd a(n, 2);
  Eigen::VectorXd y(n);
  std::vector<std::optional<double>> sigma;
  for (int r = 0; r < n; ++r) {
    a.row(r) << omega[r], 1;
    y[r] = steps[r]->summary.gyro_mean()[axis];
    sigma.push_back(GyroStdError(*steps[r], axis));
  }
  AxisRateCalibration out;
  const Fit line = LeastSquares(a, y, sigma);
  out.scale_factor = line.x[0] - 1;
  out.bias_rad_s = line.x[1];
  if (line.covariance) {
    out.scale_factor_std_error = std::sqrt((*line.covariance)(0, 0));
    out.bias_std_error = std::sqrt((*line.covariance)(1, 1));
  }

  // ± pairs by commanded magnitude.
  std::map<double, std::array<std::vector<int>, 2>> by_rate;  // |rate| -> {+, −} steps
  for (int r = 0; r < n; ++r) {
    const double rate = steps[r]->rate_rad_s;
    if (rate == 0) continue;
    by_rate[std::abs(rate)][omega[r] > 0 ? 0 : 1].push_back(r);
  }
  for (const auto& [rate, sides] : by_rate) {
    if (sides[0].empty() || sides[1].empty()) continue;
    double mean[2][2] = {};  // [side][measured, true]
    for (int side = 0; side < 2; ++side) {
      for (int r : sides[side]) {
        mean[side][0] += y[r] / sides[side].size();
        mean[side][1] += omega[r] / sides[side].size();
      }
    }
    const double k = (mean[0][0] - mean[1][0]) / (mean[0][1] - mean[1][1]);
    out.pairs.push_back({rate, k - 1, (mean[0][0] + mean[1][0]) / 2 -
                                          k * (mean[0][1] + mean[1][1]) / 2});
  }

  Eigen::MatrixXd split(n, 3);
  for (int r = 0; r < n; ++r) {
    split.row(r) << (omega[r] > 0 ? omega[r] : 0), (omega[r] < 0 ? omega[r] : 0), 1;
  }
  if (split.colPivHouseholderQr().rank() == 3) {
    const Fit sides = LeastSquares(split, y, sigma);
    out.asymmetry_ppm = (sides.x[0] - sides.x[1]) / ((sides.x[0] + sides.x[1]) / 2) * 1e6;
  } else {
    out.asymmetry_reason = "one rate in each direction and no static step: the asymmetry "
                           "cannot be told from the bias (add a static step or a second rate)";
  }
  std::vector<double> distinct;
  for (double w : omega) {
    if (std::none_of(distinct.begin(), distinct.end(),
                     [&](double d) { return std::abs(d - w) < 1e-6; })) {
      distinct.push_back(w);
    }
  }
  if (distinct.size() >= 3) {
    double largest_rate = 0;
    for (double w : omega) largest_rate = std::max(largest_rate, std::abs(w));
    out.nonlinearity_ppm = line.residual.cwiseAbs().maxCoeff() / largest_rate * 1e6;
  } else {
    out.nonlinearity_reason = "fewer than three distinct rates: a straight line fits exactly";
  }
  return out;
}

}  // namespace

SummaryOptions RateStepSummaryOptions(const SummaryOptions& base) {
  SummaryOptions options = base;
  constexpr double kUnlimited = std::numeric_limits<double>::infinity();
  options.max_motion_deg = kUnlimited;
  options.max_rate_rad_s = kUnlimited;
  options.max_accel_norm_std_m_s2 = kUnlimited;
  return options;
}

Status RateTableOptions::Check() const {
  return CheckBounds("latitude_deg", latitude_deg, kLatitudeBounds);
}

Result<RateTableCalibration> CalibrateRateTable(const std::vector<RateStep>& steps,
                                                const RateTableOptions& options) {
  if (Status s = options.Check(); !s.ok()) return s;
  if (steps.empty()) return Status::InvalidInput("a rate-table calibration needs steps");
  RateTableCalibration out;
  out.earth_rate_up_rad_s = kEarthRate_rad_s * std::sin(options.latitude_deg * kRadPerDeg);
  std::array<std::vector<const RateStep*>, 3> by_axis;
  std::array<std::vector<double>, 3> omega;  // true rate about +axis
  for (const RateStep& step : steps) {
    const int i = step.axis.axis;
    Eigen::Vector3d truth = Eigen::Vector3d::Zero();
    truth[i] = step.axis.sign * (step.rate_rad_s + out.earth_rate_up_rad_s);
    if (Status s = CheckStep(step, truth, options); !s.ok()) return s;
    by_axis[i].push_back(&step);
    omega[i].push_back(truth[i]);
    out.steps.push_back({step.summary.file, step.axis, step.rate_rad_s, truth,
                         step.summary.gyro_mean(), std::nullopt});
  }
  for (int i = 0; i < 3; ++i) {
    if (by_axis[i].empty()) continue;
    const bool positive = std::any_of(by_axis[i].begin(), by_axis[i].end(), [](const RateStep* s) {
      return s->rate_rad_s * s->axis.sign > 0;
    });
    const bool negative = std::any_of(by_axis[i].begin(), by_axis[i].end(), [](const RateStep* s) {
      return s->rate_rad_s * s->axis.sign < 0;
    });
    if (positive != negative) {
      return Status::InvalidInput(std::string("axis ") + char('x' + i) + ": every step turns " +
                                  (positive ? "counterclockwise" : "clockwise") + " about +" +
                                  char('x' + i) + ": the opposite direction is needed to tell "
                                  "the scale factor from the bias");
    }
    if (!positive) {
      return Status::InvalidInput(std::string("axis ") + char('x' + i) +
                                  ": only static steps: turn the table in both directions");
    }
    out.axes[i] = CalibrateAxis(by_axis[i], omega[i], i);
  }

  std::string missing;
  for (int i = 0; i < 3; ++i) {
    if (by_axis[i].empty()) missing += std::string(missing.empty() ? "" : ", ") + char('x' + i);
  }
  if (!missing.empty()) {
    out.full_reason = "no steps about " + missing + ": the misalignment needs steps about "
                      "all three axes";
    return out;
  }
  // Static steps stay out: their horizontal axes see the horizontal Earth rate,
  // which depends on the unknown heading (turning steps average it out).
  std::vector<int> turning;
  for (int r = 0; r < static_cast<int>(steps.size()); ++r) {
    if (steps[r].rate_rad_s != 0) turning.push_back(r);
  }
  const int n = static_cast<int>(turning.size());
  Eigen::MatrixXd a(n, 4);
  for (int r = 0; r < n; ++r) a.row(r) << out.steps[turning[r]].true_rate_rad_s.transpose(), 1;
  RateTableCalibration::Full full;
  Eigen::Matrix3d m;
  Eigen::Matrix3d m_se;
  bool have_se = true;
  for (int j = 0; j < 3; ++j) {
    Eigen::VectorXd y(n);
    std::vector<std::optional<double>> sigma;
    for (int r = 0; r < n; ++r) {
      const RateTableStepResult& step = out.steps[turning[r]];
      y[r] = step.measured_rad_s[j] - step.true_rate_rad_s[j];
      sigma.push_back(GyroStdError(steps[turning[r]], j));
    }
    const Fit row = LeastSquares(a, y, sigma);
    m.row(j) = row.x.head<3>().transpose();
    full.bias[j] = row.x[3];
    if (row.covariance) {
      for (int k = 0; k < 3; ++k) m_se(j, k) = std::sqrt((*row.covariance)(k, k));
      if (!full.bias_std_error) full.bias_std_error = Eigen::Vector3d::Zero();
      (*full.bias_std_error)[j] = std::sqrt((*row.covariance)(3, 3));
    } else {
      have_se = false;
    }
  }
  full.scale_factor = m.diagonal();
  full.misalignment = m;
  full.misalignment.diagonal().setZero();
  if (have_se) {
    full.scale_factor_std_error = m_se.diagonal();
    full.misalignment_std_error = m_se;
    full.misalignment_std_error->diagonal().setZero();
  } else {
    full.bias_std_error.reset();
  }
  full.correction.matrix = (Eigen::Matrix3d::Identity() + m).inverse();
  full.correction.offset = full.bias;
  for (int r : turning) {
    RateTableStepResult& s = out.steps[r];
    s.residual_rad_s = s.measured_rad_s - ((Eigen::Matrix3d::Identity() + m) * s.true_rate_rad_s +
                                           full.bias);
  }
  out.full = full;
  return out;
}

}  // namespace imucal
