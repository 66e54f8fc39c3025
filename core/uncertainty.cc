#include "core/uncertainty.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

#include <Eigen/LU>

#include "core/earth.h"
#include "core/messages.h"
#include "core/units.h"

namespace imucal {
namespace {

using text::Format;

// W = Aᵀ (A Aᵀ)⁻¹ of the least-squares fit (core/six_position.cc), rows in pose order.
Eigen::Matrix<double, 6, 4> Weights(const SixPositionCalibration& cal) {
  Eigen::Matrix<double, 4, 6> A = Eigen::Matrix<double, 4, 6>::Zero();
  for (int p = 0; p < 6; ++p) {
    const Orientation o = cal.positions[p].orientation;
    A(o.axis, p) = cal.gravity_m_s2 * o.sign;
    A(3, p) = 1;
  }
  return A.transpose() * (A * A.transpose()).inverse();
}

// The accelerometer's uncertainties from a 3×4 one of [I + M | b].
AccelUncertainty FromX(const Eigen::Matrix<double, 3, 4>& u) {
  AccelUncertainty a;
  a.bias = u.col(3);
  a.scale_factor = u.leftCols<3>().diagonal();
  a.misalignment = u.leftCols<3>();
  a.misalignment.diagonal().setZero();
  return a;
}

UncertaintyContribution Noise(const SixPositionCalibration& cal) {
  const AccelCalibration& acc = cal.accelerometer;
  const GyroCalibration& gyro = cal.gyroscope;
  UncertaintyContribution c{"noise",
                            "standard errors of the pose means (batch means of each recording)",
                            true,
                            AccelUncertainty{*acc.bias_std_error, *acc.scale_factor_std_error,
                                             *acc.misalignment_std_error},
                            {*gyro.bias_std_error, std::nullopt, std::nullopt}};
  if (gyro.scale_factor) c.gyroscope.scale_factor = *gyro.scale_factor_std_error;
  return c;
}

UncertaintyContribution Gravity(const SixPositionCalibration& cal, const UncertaintyInputs& in) {
  const bool given = cal.gravity_source == GravitySource::kGiven;
  const double u = in.gravity_m_s2.value_or(given ? kGivenGravityUncertainty_m_s2
                                                   : kWgs84GravityUncertainty_m_s2);
  UncertaintyContribution c;
  c.source = "gravity";
  c.accelerometer.emplace();
  c.basis = given ? Format("measured local gravity %.7g m/s2, standard uncertainty %.2g m/s2",
                           cal.gravity_m_s2, u)
                  : Format("WGS-84 normal gravity %.7g m/s2 at %.5g deg, %.4g m: standard "
                           "uncertainty %.2g m/s2 for the local anomaly and the height",
                           cal.gravity_m_s2, cal.latitude_deg, cal.height_m, u);
  // I + M scales with 1/g; the bias does not depend on g.
  const AccelCalibration& acc = cal.accelerometer;
  const double rel = u / cal.gravity_m_s2;
  c.accelerometer->scale_factor = (Eigen::Vector3d::Ones() + acc.scale_factor).cwiseAbs() * rel;
  c.accelerometer->misalignment = acc.misalignment.cwiseAbs() * rel;
  if (cal.gyroscope.scale_factor) c.gyroscope.scale_factor = Eigen::Vector3d::Zero();
  return c;
}

UncertaintyContribution Fixture(const SixPositionCalibration& cal, const UncertaintyInputs& in,
                                const Eigen::Matrix<double, 6, 4>& W) {
  const double theta = in.fixture_deg * kRadPerDeg;
  const double g = cal.gravity_m_s2;
  Eigen::Matrix3d I_M = Eigen::Matrix3d::Identity() + cal.accelerometer.misalignment;
  I_M.diagonal() += cal.accelerometer.scale_factor;
  // Each pose tilts independently about its two horizontal axes.
  Eigen::Matrix<double, 3, 4> var = Eigen::Matrix<double, 3, 4>::Zero();
  for (int p = 0; p < 6; ++p) {
    for (int a = 0; a < 3; ++a) {
      if (a == cal.positions[p].orientation.axis) continue;
      const Eigen::Vector3d du = g * theta * I_M.col(a);
      var += (du * W.row(p)).cwiseAbs2();
    }
  }
  UncertaintyContribution c;
  c.source = "fixture";
  c.basis = Format("orientation of each pose, standard uncertainty %.3g deg about each "
                   "horizontal axis",
                   in.fixture_deg);
  c.accelerometer = FromX(var.cwiseSqrt());
  // Up and down means: a tilt toward north lets in the horizontal Earth rate.
  // The scale factor, their difference over 2Ω sin φ.
  const double horizontal_rate =
      kEarthRate_rad_s * std::cos(cal.latitude_deg * kRadPerDeg);
  c.gyroscope.bias = Eigen::Vector3d::Constant(horizontal_rate * theta / std::sqrt(2.0));
  if (cal.gyroscope.scale_factor) {
    c.gyroscope.scale_factor = Eigen::Vector3d::Constant(
        horizontal_rate * theta / (std::sqrt(2.0) * std::abs(cal.earth_rate_up_rad_s)));
  }
  return c;
}

// A bias coefficient bounded by ±c (rectangular, u = c/√3) moves every pose by
// k (T_p − T̄) on each axis: one unknown k per axis, so the poses' effects add
// before squaring.
UncertaintyContribution Temperature(const SixPositionCalibration& cal,
                                    const UncertaintyInputs& in,
                                    const Eigen::Matrix<double, 6, 4>& W) {
  UncertaintyContribution c;
  c.source = "temperature";
  c.accelerometer.emplace();
  Eigen::Matrix<double, 6, 1> dT;
  for (int p = 0; p < 6; ++p) {
    const std::optional<double>& t = cal.positions[p].summary.temperature_c;
    if (!t || !cal.temperature_c) {
      c.evaluated = false;
      c.basis = "not evaluated: the recordings have no temperature";
      return c;
    }
    dT[p] = *t - *cal.temperature_c;
  }
  if (!in.accel_bias_tempco_m_s2_per_c || !in.gyro_bias_tempco_rad_s_per_c) {
    c.evaluated = false;
    c.basis = Format("not evaluated: no bias temperature coefficients given (the poses span "
                     "%.3g degC)",
                     dT.maxCoeff() - dT.minCoeff());
    return c;
  }
  const double ka = *in.accel_bias_tempco_m_s2_per_c / std::sqrt(3.0);
  const double kg = *in.gyro_bias_tempco_rad_s_per_c / std::sqrt(3.0);
  c.basis = Format("poses span %.3g degC about the run's %.4g degC; bias coefficients within "
                   "+-%.3g m/s2/degC and +-%.3g rad/s/degC",
                   dT.maxCoeff() - dT.minCoeff(), *cal.temperature_c,
                   *in.accel_bias_tempco_m_s2_per_c, *in.gyro_bias_tempco_rad_s_per_c);
  const Eigen::RowVector4d effect = (dT.transpose() * W).cwiseAbs();  // δX_ij = k_i effect_j
  c.accelerometer = FromX(Eigen::Vector3d::Constant(ka) * effect);
  const double two_rate = 2 * std::abs(cal.earth_rate_up_rad_s);
  Eigen::Vector3d scale;
  for (int i = 0; i < 3; ++i) {
    const double up = dT[2 * i], down = dT[2 * i + 1];
    c.gyroscope.bias[i] = kg * std::abs((up + down) / 2);
    scale[i] = kg * std::abs(up - down) / two_rate;
  }
  if (cal.gyroscope.scale_factor) c.gyroscope.scale_factor = scale;
  return c;
}

// The walk's means over recordings starting at `start` with `length` (seconds,
// any origin), their covariance per unit K²: for Brownian motion Cov(W(s), W(t)) =
// min(s, t), so two recordings' means covary by the earlier one's mid time and a
// recording's mean varies by its start + length/3. Estimates whose coefficients
// sum to zero do not depend on the origin.
Eigen::MatrixXd WalkCovariance(const Eigen::VectorXd& start, const Eigen::VectorXd& length) {
  const Eigen::Index n = start.size();
  Eigen::MatrixXd c(n, n);
  for (Eigen::Index p = 0; p < n; ++p) {
    for (Eigen::Index q = 0; q < n; ++q) {
      const Eigen::Index earlier = start[p] <= start[q] ? p : q;
      c(p, q) = p == q ? start[p] + length[p] / 3 : start[earlier] + length[earlier] / 2;
    }
  }
  return c;
}

// The recordings' starts when one clock placed them all (SampleTimeFine counting on
// between recordings: no two overlap, none starts more than kMaxPoseGap_s after
// the one before), from the earliest; nullopt otherwise.
std::optional<Eigen::VectorXd> OnOneClock(const std::vector<const PositionSummary*>& recordings,
                                          const Eigen::VectorXd& length) {
  const std::size_t n = recordings.size();
  Eigen::VectorXd start(n);
  for (std::size_t p = 0; p < n; ++p) {
    if (!recordings[p]->start_s) return std::nullopt;
    start[p] = *recordings[p]->start_s;
  }
  std::vector<std::size_t> order(n);
  for (std::size_t p = 0; p < n; ++p) order[p] = p;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return start[a] < start[b]; });
  for (std::size_t i = 1; i < n; ++i) {
    const double end = start[order[i - 1]] + length[order[i - 1]];
    if (start[order[i]] < end - 1e-6 * length[order[i - 1]] || start[order[i]] > end + kMaxPoseGap_s) {
      return std::nullopt;
    }
  }
  return Eigen::VectorXd(start.array() - start[order[0]]);
}

constexpr double kWalkDetection = 3;

// Each channel's bias walk K², pooled over the recordings (each one's estimate may
// be below zero), and counted where the pooled test estimate stands out of the
// white noise by kWalkDetection of its standard deviations (as computed; its real
// spread is about 1.15 times that, so about 2 % of channels without a walk count
// one in six_position_coverage_test); 0 elsewhere.
struct PooledWalk {
  Eigen::Matrix<double, kChannelCount, 1> k2 = Eigen::Matrix<double, kChannelCount, 1>::Zero();
  Eigen::VectorXd length;  // of each recording, s
  std::string undetected;  // the channels without a walk, by name
  std::optional<std::string> missing;  // a recording without an estimate, by name
};

PooledWalk PoolWalk(const std::vector<const PositionSummary*>& recordings) {
  PooledWalk pooled;
  const double n = static_cast<double>(recordings.size());
  pooled.length = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(recordings.size()));
  Eigen::Matrix<double, kChannelCount, 1> test = pooled.k2, test_variance = pooled.k2;
  for (std::size_t p = 0; p < recordings.size(); ++p) {
    const PositionSummary& s = *recordings[p];
    for (int ch = 0; ch < kChannelCount; ++ch) {
      const std::optional<BiasWalkEstimate>& walk = s.channels[ch].bias_walk;
      if (!s.duration_s || !walk) {
        pooled.missing = s.file;
        return pooled;
      }
      pooled.k2[ch] += walk->k2 / n;
      test[ch] += walk->k2_test / n;
      test_variance[ch] += std::pow(walk->k2_test_sd / n, 2);
    }
    pooled.length[static_cast<Eigen::Index>(p)] = *s.duration_s;
  }
  for (int ch = 0; ch < kChannelCount; ++ch) {
    if (test[ch] > kWalkDetection * std::sqrt(test_variance[ch]) && pooled.k2[ch] > 0) continue;
    pooled.k2[ch] = 0;
    pooled.undetected += std::string(pooled.undetected.empty() ? "" : ", ") + kChannelNames[ch];
  }
  return pooled;
}

using PoseVector = Eigen::Matrix<double, 6, 1>;

// The poses' placements the drift is judged on: the one their clock gives, or
// every order of six back-to-back poses (the largest value is taken).
struct PosePlacements {
  std::vector<Eigen::MatrixXd> covariances;
  std::string basis;
};

PosePlacements Placements(const SixPositionCalibration& cal, const Eigen::VectorXd& length) {
  std::vector<const PositionSummary*> poses;
  for (const CalibratedPosition& p : cal.positions) poses.push_back(&p.summary);
  if (const std::optional<Eigen::VectorXd> start = OnOneClock(poses, length)) {
    double span = 0;
    for (int p = 0; p < 6; ++p) span = std::max(span, (*start)[p] + length[p]);
    return {{WalkCovariance(*start, length)},
            Format("the poses placed by their clock: recorded over %.0f s", span)};
  }
  PosePlacements all;
  std::array<int, 6> order = {0, 1, 2, 3, 4, 5};
  Eigen::VectorXd start(6);
  do {
    double t = 0;
    for (int p : order) {
      start[p] = t;
      t += length[p] + kUntimedPoseGap_s;
    }
    all.covariances.push_back(WalkCovariance(start, length));
  } while (std::next_permutation(order.begin(), order.end()));
  all.basis = Format("the poses' times unknown (not one clock, or more than %.0f s apart): the "
                     "order of six poses %.0f s apart that drifts most",
                     kMaxPoseGap_s, kUntimedPoseGap_s);
  return all;
}

UncertaintyContribution InRunDrift(const SixPositionCalibration& cal,
                                   const Eigen::Matrix<double, 6, 4>& W) {
  UncertaintyContribution c;
  c.source = "in_run_drift";
  c.accelerometer.emplace();
  if (cal.gyroscope.scale_factor) c.gyroscope.scale_factor = Eigen::Vector3d::Zero();
  std::vector<const PositionSummary*> poses;
  for (const CalibratedPosition& p : cal.positions) poses.push_back(&p.summary);
  const PooledWalk pooled = PoolWalk(poses);
  if (pooled.missing) {
    c.evaluated = false;
    c.basis = "not evaluated: " + text::Quote(*pooled.missing) + " gives no bias walk (a summary "
              "sent without samples, or a recording without a sample rate)";
    return c;
  }
  const PosePlacements placements = Placements(cal, pooled.length);
  const auto drift = [&](int channel, const PoseVector& coefficients) {
    double most = 0;
    for (const Eigen::MatrixXd& cov : placements.covariances) {
      most = std::max(most, coefficients.dot(cov * coefficients));
    }
    return std::sqrt(pooled.k2[channel] * most);
  };
  // The truth is the mean bias over the test's samples.
  const PoseVector truth = pooled.length / pooled.length.sum();
  Eigen::Matrix<double, 3, 4> accel;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 4; ++j) accel(i, j) = drift(i, W.col(j) - (j == 3 ? truth : PoseVector::Zero()));
  }
  c.accelerometer = FromX(accel);
  const double r = cal.earth_rate_up_rad_s;
  for (int k = 0; k < 3; ++k) {
    PoseVector pair = PoseVector::Zero();
    pair[2 * k] = pair[2 * k + 1] = 0.5;
    c.gyroscope.bias[k] = drift(3 + k, pair - truth);
    if (c.gyroscope.scale_factor) {
      PoseVector split = PoseVector::Zero();
      split[2 * k] = 1 / (2 * r);
      split[2 * k + 1] = -1 / (2 * r);
      (*c.gyroscope.scale_factor)[k] = drift(3 + k, split);
    }
  }
  const auto walk = [&](int first) {
    return Format("%.2g, %.2g, %.2g", std::sqrt(pooled.k2[first]), std::sqrt(pooled.k2[first + 1]),
                  std::sqrt(pooled.k2[first + 2]));
  };
  c.basis = "bias random walk from the poses' Allan variance (batches T/64 to T/2, pooled): "
            "accelerometer " + walk(0) + " m/s2/rt(s), gyroscope " + walk(3) + " rad/s/rt(s)" +
            (pooled.undetected.empty() ? "" : Format(" (0 where no walk stands %.0f sigma out of the white "
                                                     "noise: ",
                                                     kWalkDetection) +
                                                  pooled.undetected + ")") +
            "; the bias is the test's mean; " + placements.basis;
  return c;
}

// Six poses cannot estimate the gyroscope's misalignment m_kj; with axis k up
// or down the other axes read the horizontal Earth rate h, and the up/down mean
// keeps Σ_j m_kj (h_j⁺ + h_j⁻)/2, the scale factor Σ_j m_kj (h_j⁺ − h_j⁻)/(2Ω sin φ).
UncertaintyContribution GyroMisalignment(const SixPositionCalibration& cal,
                                         const UncertaintyInputs& in) {
  const double u_m = in.gyro_misalignment_mrad * 1e-3 / std::sqrt(3.0);
  const double horizontal = kEarthRate_rad_s * std::cos(cal.latitude_deg * kRadPerDeg);
  std::array<Eigen::Vector3d, 6> h;
  for (int p = 0; p < 6; ++p) {
    h[p] = cal.positions[p].summary.gyro_mean() - cal.gyroscope.bias;
    h[p][cal.positions[p].orientation.axis] = 0;
    // Noise can make the reading larger than the Earth rate can be.
    if (h[p].norm() > horizontal) h[p] *= horizontal / h[p].norm();
  }
  UncertaintyContribution c;
  c.source = "gyro_misalignment";
  c.basis = Format("gyroscope misalignment within +-%.3g mrad (rectangular), which six poses "
                   "cannot estimate, times the horizontal Earth rate (at most %.3g rad/s) the "
                   "other axes read in each pose",
                   in.gyro_misalignment_mrad, horizontal);
  if (cal.gyroscope.scale_factor) c.gyroscope.scale_factor = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    c.gyroscope.bias[k] = u_m * ((h[2 * k] + h[2 * k + 1]) / 2).norm();
    if (c.gyroscope.scale_factor) {  // reported only where Ω sin φ is far from zero
      (*c.gyroscope.scale_factor)[k] =
          u_m * ((h[2 * k] - h[2 * k + 1]) / (2 * cal.earth_rate_up_rad_s)).norm();
    }
  }
  return c;
}

// The contributions combined in quadrature into the budget's members (those the
// budget has: an accelerometer, a gyroscope scale factor, a misalignment).
void Combine(UncertaintyBudget* b) {
  const auto add = [](auto* sum, const auto& part) {
    if (sum && part) *sum += part->cwiseAbs2();
  };
  for (const UncertaintyContribution& c : b->contributions) {
    if (!c.evaluated) continue;
    if (b->accelerometer && c.accelerometer) {
      b->accelerometer->bias += c.accelerometer->bias.cwiseAbs2();
      b->accelerometer->scale_factor += c.accelerometer->scale_factor.cwiseAbs2();
      b->accelerometer->misalignment += c.accelerometer->misalignment.cwiseAbs2();
    }
    b->gyroscope.bias += c.gyroscope.bias.cwiseAbs2();
    add(b->gyroscope.scale_factor ? &*b->gyroscope.scale_factor : nullptr, c.gyroscope.scale_factor);
    add(b->gyroscope.misalignment ? &*b->gyroscope.misalignment : nullptr, c.gyroscope.misalignment);
  }
  if (AccelUncertainty* a = b->accelerometer ? &*b->accelerometer : nullptr) {
    a->bias = a->bias.cwiseSqrt();
    a->scale_factor = a->scale_factor.cwiseSqrt();
    a->misalignment = a->misalignment.cwiseSqrt();
  }
  GyroUncertainty& g = b->gyroscope;
  g.bias = g.bias.cwiseSqrt();
  if (g.scale_factor) *g.scale_factor = g.scale_factor->cwiseSqrt();
  if (g.misalignment) *g.misalignment = g.misalignment->cwiseSqrt();
}

// How the full model's row j (the fit of gyroscope channel j, independent of the
// others) answers a move of each turning step's mean on that channel: by refitting
// with one step moved at a time (the fit is linear in the means). For channel j,
// params(k, q): k = 0 the bias b_j, k = 1 + i the entry M(j, i) (the scale factor
// at i = j); residuals(r, q): turning step r's residual.
struct StepSensitivity {
  std::vector<std::size_t> turning;  // the steps in the full model, by index
  std::array<Eigen::MatrixXd, 3> params, residuals;
};

Result<StepSensitivity> Sensitivities(const std::vector<RateStep>& steps,
                                      const RateTableOptions& options,
                                      const RateTableCalibration& cal) {
  constexpr double kMove = 1e-5;  // rad/s
  StepSensitivity out;
  for (std::size_t r = 0; r < steps.size(); ++r) {
    if (cal.steps[r].residual_rad_s) out.turning.push_back(r);
  }
  const Eigen::Index n = static_cast<Eigen::Index>(out.turning.size());
  for (int j = 0; j < 3; ++j) {
    out.params[j] = Eigen::MatrixXd::Zero(4, n);
    out.residuals[j] = Eigen::MatrixXd::Zero(n, n);
  }
  const RateTableCalibration::Full& full = *cal.full;
  for (Eigen::Index q = 0; q < n; ++q) {
    std::vector<RateStep> moved = steps;
    for (int j = 0; j < 3; ++j) moved[out.turning[q]].summary.channels[3 + j].mean += kMove;
    Result<RateTableCalibration> refit = CalibrateRateTable(moved, options);
    if (!refit.ok()) return refit.status();
    if (!refit->full) return Status::Internal("the refit of the moved steps has no full model");
    const RateTableCalibration::Full& f = *refit->full;
    for (int j = 0; j < 3; ++j) {
      out.params[j](0, q) = (f.bias[j] - full.bias[j]) / kMove;
      for (int i = 0; i < 3; ++i) {
        const double now = i == j ? f.scale_factor[j] : f.misalignment(j, i);
        const double before = i == j ? full.scale_factor[j] : full.misalignment(j, i);
        out.params[j](1 + i, q) = (now - before) / kMove;
      }
      for (Eigen::Index r = 0; r < n; ++r) {
        const std::size_t step = out.turning[r];
        out.residuals[j](r, q) =
            ((*refit->steps[step].residual_rad_s)[j] - (*cal.steps[step].residual_rad_s)[j]) / kMove;
      }
    }
  }
  return out;
}

// Row j's parameter k of the sensitivities' order (0 the bias, 1 + i the entry
// M(j, i), the scale factor at i = j) in `g`, which has all three members.
double& ParameterOf(GyroUncertainty& g, int j, int k) {
  if (k == 0) return g.bias[j];
  return k - 1 == j ? (*g.scale_factor)[j] : (*g.misalignment)(j, k - 1);
}

GyroUncertainty NoUncertainty() {
  return {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero()};
}

// The full model's change, as absolute values, when each turning step's gyroscope
// means move by `move(step)` (the fit is linear in them).
GyroUncertainty Propagate(const std::vector<RateStep>& steps, const StepSensitivity& sens,
                          const std::function<Eigen::Vector3d(const RateStep&)>& move) {
  const Eigen::Index n = static_cast<Eigen::Index>(sens.turning.size());
  std::vector<Eigen::Vector3d> moves;
  for (std::size_t r : sens.turning) moves.push_back(move(steps[r]));
  GyroUncertainty g = NoUncertainty();
  for (int j = 0; j < 3; ++j) {
    Eigen::VectorXd m(n);
    for (Eigen::Index q = 0; q < n; ++q) m[q] = moves[static_cast<std::size_t>(q)][j];
    const Eigen::VectorXd change = sens.params[j] * m;
    for (int k = 0; k < 4; ++k) ParameterOf(g, j, k) = std::abs(change[k]);
  }
  return g;
}

// Each turning step's standard error on gyroscope channel j, or the refusal.
Result<double> StepError(const RateStep& step, int j) {
  const std::optional<double>& se = step.summary.channels[3 + j].std_error;
  if (!se || !(*se > 0)) {
    return Status::InvalidInput(step.summary.file + " has no standard error: the noise of the "
                                "means, and so the uncertainty, is unknown");
  }
  return *se;
}

// A bias random walk through the session, when the steps' own clock places them
// (one recording clock): its covariance of the turning steps' means per unit K²,
// and each channel's K² from the scatter of the steps about the fit. The steps'
// residuals r = R (d + e) (R their sensitivities, d the walk's step means, e the
// noise) have E[χ²] = ν + K² Σ_r (R C Rᵀ)_rr / se_r², so K² = max(0, (χ² − ν)/that
// sum): a method-of-moments estimate from the whole session, where a step of half
// a minute says little of a walk on its own. Without one clock, nullopt: the
// noise's Birge ratios then state the scatter.
struct StepWalk {
  std::optional<Eigen::MatrixXd> covariance;
  Eigen::Vector3d k2 = Eigen::Vector3d::Zero();
  Eigen::VectorXd length;  // of each turning step, s
  std::string basis;
};

Result<StepWalk> WalkOfSteps(const std::vector<RateStep>& steps, const RateTableCalibration& cal,
                             const StepSensitivity& sens) {
  StepWalk w;
  const Eigen::Index n = static_cast<Eigen::Index>(sens.turning.size());
  std::vector<const PositionSummary*> turning;
  w.length.resize(n);
  for (Eigen::Index r = 0; r < n; ++r) {
    const PositionSummary& s = steps[sens.turning[r]].summary;
    turning.push_back(&s);
    w.length[r] = s.duration_s.value_or(0);
  }
  const std::optional<Eigen::VectorXd> start =
      w.length.minCoeff() > 0 ? OnOneClock(turning, w.length) : std::nullopt;
  // A full model has six turning steps at least (each axis both ways): ν > 0.
  const int dof = static_cast<int>(n) - 4;
  if (!start) {
    w.basis = Format("not evaluated: the steps' times do not place them on one clock (a "
                     "recording without times, steps that overlap, or more than %.0f s apart); "
                     "the noise's Birge ratios state what the steps scatter",
                     kMaxPoseGap_s);
    return w;
  }
  w.covariance = WalkCovariance(*start, w.length);
  for (int j = 0; j < 3; ++j) {
    const Eigen::MatrixXd spread = sens.residuals[j] * *w.covariance * sens.residuals[j].transpose();
    double chi2 = 0, per_k2 = 0;
    for (Eigen::Index r = 0; r < n; ++r) {
      Result<double> se = StepError(steps[sens.turning[r]], j);
      if (!se.ok()) return se.status();
      chi2 += std::pow((*cal.steps[sens.turning[r]].residual_rad_s)[j] / *se, 2);
      per_k2 += spread(r, r) / (*se * *se);
    }
    if (per_k2 > 0) w.k2[j] = std::max(0.0, (chi2 - dof) / per_k2);
  }
  double span = 0;
  for (Eigen::Index p = 0; p < n; ++p) span = std::max(span, (*start)[p] + w.length[p]);
  w.basis = Format("bias random walk from the steps' scatter about the fit beyond their standard "
                   "errors (chi-square over %d degrees of freedom against what a walk through the "
                   "session makes it): gyroscope %.2g, %.2g, %.2g rad/s/rt(s); the bias is the "
                   "session's mean; the steps placed by their clock: recorded over %.0f s",
                   dof, std::sqrt(w.k2[0]), std::sqrt(w.k2[1]), std::sqrt(w.k2[2]), span);
  return w;
}

// The fit's standard errors. Without a walk model (no one clock), each axis's row
// is scaled by its Birge ratio √(χ²/ν) when that exceeds 1: a bias that wanders
// between steps scatters them more than each recording's own standard errors say,
// and the residuals show it. With one, the walk's contribution states that.
Result<UncertaintyContribution> StepNoise(const std::vector<RateStep>& steps,
                                          const RateTableCalibration& cal,
                                          const StepSensitivity& sens, const StepWalk& walk) {
  const RateTableCalibration::Full& full = *cal.full;
  Eigen::Vector3d chi2 = Eigen::Vector3d::Zero();
  for (std::size_t r : sens.turning) {
    for (int j = 0; j < 3; ++j) {
      Result<double> se = StepError(steps[r], j);
      if (!se.ok()) return se.status();
      chi2[j] += std::pow((*cal.steps[r].residual_rad_s)[j] / *se, 2);
    }
  }
  const int dof = static_cast<int>(sens.turning.size()) - 4;
  Eigen::Vector3d birge = Eigen::Vector3d::Ones();
  if (dof > 0 && !walk.covariance) birge = (chi2 / dof).cwiseSqrt().cwiseMax(1.0);
  UncertaintyContribution c;
  c.source = "noise";
  c.basis = walk.covariance
                ? std::string("standard errors of the steps' means (batch means of each recording) "
                              "through the weighted least squares")
                : Format("standard errors of the steps' means (batch means of each recording) "
                         "through the weighted least squares; rows x, y, z scaled by their Birge "
                         "ratios %.3g, %.3g, %.3g (chi-square of the residuals over %d degrees of "
                         "freedom, at least 1)",
                         birge[0], birge[1], birge[2], dof);
  c.gyroscope = {full.bias_std_error->cwiseProduct(birge),
                 Eigen::Vector3d(full.scale_factor_std_error->cwiseProduct(birge)),
                 Eigen::Matrix3d(birge.asDiagonal() * *full.misalignment_std_error)};
  return c;
}

// The walk moves the steps' means by d_q, its mean over step q less its mean over
// the session (the truth of the bias): each parameter p = s·ū errs by s·d, of
// variance K² sᵀ C s (s less the session's weights for the bias).
UncertaintyContribution StepDrift(const StepSensitivity& sens, const StepWalk& walk) {
  UncertaintyContribution c;
  c.source = "in_run_drift";
  c.basis = walk.basis;
  c.gyroscope = NoUncertainty();
  if (!walk.covariance) {
    c.evaluated = false;
    return c;
  }
  const Eigen::VectorXd truth = walk.length / walk.length.sum();
  for (int j = 0; j < 3; ++j) {
    const auto sd = [&](const Eigen::VectorXd& s) {
      return std::sqrt(walk.k2[j] * s.dot(*walk.covariance * s));
    };
    for (int k = 0; k < 4; ++k) {
      ParameterOf(c.gyroscope, j, k) =
          sd(sens.params[j].row(k).transpose() - (k == 0 ? truth : Eigen::VectorXd::Zero(truth.size())));
    }
  }
  return c;
}

Eigen::Matrix3d IPlusM(const RateTableCalibration::Full& full) {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity() + full.misalignment;
  k.diagonal() += full.scale_factor;
  return k;
}

UncertaintyContribution ReferenceRate(const std::vector<RateStep>& steps,
                                      const StepSensitivity& sens, const RateTableCalibration& cal,
                                      const UncertaintyInputs& in) {
  const Eigen::Matrix3d k = IPlusM(*cal.full);
  const double u = in.reference_rate_ppm * 1e-6;
  const GyroUncertainty g = Propagate(steps, sens, [&](const RateStep& s) {
    return Eigen::Vector3d(k.col(s.axis.axis) * s.axis.sign * s.rate_rad_s * u);
  });
  return UncertaintyContribution{
      "reference_rate",
      Format("the table's rates, relative standard uncertainty %.3g ppm, one error common to "
             "every step",
             in.reference_rate_ppm),
      true, std::nullopt, g};
}

// Each mounting (the steps with one axis up) tilts on its own, about each of the
// two axes perpendicular to the table's: independent contributions, summed in
// quadrature.
UncertaintyContribution Mounting(const std::vector<RateStep>& steps, const StepSensitivity& sens,
                                 const RateTableCalibration& cal, const UncertaintyInputs& in) {
  const Eigen::Matrix3d k = IPlusM(*cal.full);
  const double theta = in.fixture_deg * kRadPerDeg;
  const double up_rate = cal.earth_rate_up_rad_s;
  GyroUncertainty var = NoUncertainty();
  for (int index = 0; index < 6; ++index) {
    const Orientation mounting = Orientation::FromIndex(index);
    for (int a = 0; a < 3; ++a) {
      if (a == mounting.axis) continue;
      const GyroUncertainty g = Propagate(steps, sens, [&](const RateStep& s) {
        if (s.axis != mounting) return Eigen::Vector3d(Eigen::Vector3d::Zero());
        return Eigen::Vector3d(k.col(a) * s.axis.sign * (s.rate_rad_s + up_rate) * theta);
      });
      var.bias += g.bias.cwiseAbs2();
      *var.scale_factor += g.scale_factor->cwiseAbs2();
      *var.misalignment += g.misalignment->cwiseAbs2();
    }
  }
  return UncertaintyContribution{
      "fixture",
      Format("each mounting's axis against the table's axis, standard uncertainty %.3g deg "
             "about each perpendicular",
             in.fixture_deg),
      true, std::nullopt,
      {var.bias.cwiseSqrt(), Eigen::Vector3d(var.scale_factor->cwiseSqrt()),
       Eigen::Matrix3d(var.misalignment->cwiseSqrt())}};
}

// A bias coefficient bounded by ±c per axis (rectangular, u = c/√3) moves each
// step by k (T_r − T̄): one unknown per axis, each axis's row of the fit its own.
UncertaintyContribution StepTemperature(const std::vector<RateStep>& steps,
                                        const StepSensitivity& sens, const UncertaintyInputs& in) {
  UncertaintyContribution c;
  c.source = "temperature";
  double mean = 0, low = 0, high = 0;
  for (std::size_t r = 0; r < steps.size(); ++r) {
    const std::optional<double>& t = steps[r].summary.temperature_c;
    if (!t) {
      c.evaluated = false;
      c.basis = "not evaluated: the recordings have no temperature";
      return c;
    }
    mean += *t / steps.size();
    low = r == 0 ? *t : std::min(low, *t);
    high = r == 0 ? *t : std::max(high, *t);
  }
  if (!in.gyro_bias_tempco_rad_s_per_c) {
    c.evaluated = false;
    c.basis = Format("not evaluated: no bias temperature coefficient given (the steps span "
                     "%.3g degC)",
                     high - low);
    return c;
  }
  const double k = *in.gyro_bias_tempco_rad_s_per_c / std::sqrt(3.0);
  c.gyroscope = Propagate(steps, sens, [&](const RateStep& s) {
    return Eigen::Vector3d(Eigen::Vector3d::Constant(k * (*s.summary.temperature_c - mean)));
  });
  c.basis = Format("steps span %.3g degC about their %.4g degC; bias coefficient within "
                   "+-%.3g rad/s/degC",
                   high - low, mean, *in.gyro_bias_tempco_rad_s_per_c);
  return c;
}

}  // namespace

Status UncertaintyInputs::Check() const {
  for (const Status& s :
       {gravity_m_s2 ? CheckBounds("gravity_uncertainty_m_s2", *gravity_m_s2, kGravityUncertaintyBounds)
                     : Status::Ok(),
        CheckBounds("fixture_uncertainty_deg", fixture_deg, kFixtureBounds),
        CheckBounds("reference_rate_uncertainty_ppm", reference_rate_ppm, kReferenceRateBounds),
        CheckBounds("gyro_misalignment_mrad", gyro_misalignment_mrad, kGyroMisalignmentBounds)}) {
    if (!s.ok()) return s;
  }
  return Status::Ok();
}

Result<UncertaintyBudget> SixPositionUncertainty(const SixPositionCalibration& cal,
                                                 const UncertaintyInputs& in) {
  if (cal.mode == Mode::kSeed) {
    return Status::InvalidInput("seed mode reproduces the report's numbers, which state no "
                                "uncertainty; calibrate in standard mode for a budget");
  }
  const AccelCalibration& acc = cal.accelerometer;
  if (!acc.bias_std_error || !acc.misalignment_std_error || !cal.gyroscope.bias_std_error) {
    return Status::InvalidInput("the poses carry no standard errors (summaries without std and "
                                "samples): the noise of the means, and so the uncertainty, is "
                                "unknown");
  }
  if (Status s = in.Check(); !s.ok()) return s;
  const Eigen::Matrix<double, 6, 4> W = Weights(cal);
  UncertaintyBudget b;
  b.contributions = {Noise(cal),          Gravity(cal, in),       Fixture(cal, in, W),
                     Temperature(cal, in, W), InRunDrift(cal, W), GyroMisalignment(cal, in)};
  b.accelerometer.emplace();
  if (cal.gyroscope.scale_factor) b.gyroscope.scale_factor = Eigen::Vector3d::Zero();
  Combine(&b);
  return b;
}

Result<UncertaintyBudget> RateTableUncertainty(const std::vector<RateStep>& steps,
                                               const RateTableOptions& options,
                                               const RateTableCalibration& cal,
                                               const UncertaintyInputs& in) {
  if (!cal.full) {
    return Status::InvalidInput("no full model (" + cal.full_reason + "): the uncertainty is "
                                "stated for the full model's parameters");
  }
  const RateTableCalibration::Full& full = *cal.full;
  if (!full.bias_std_error || !full.scale_factor_std_error || !full.misalignment_std_error) {
    return Status::InvalidInput("the steps carry no standard errors: the noise of the means, and "
                                "so the uncertainty, is unknown");
  }
  if (Status s = in.Check(); !s.ok()) return s;
  UncertaintyBudget b;
  b.gyroscope = NoUncertainty();
  Result<StepSensitivity> sens = Sensitivities(steps, options, cal);
  if (!sens.ok()) return sens.status();
  Result<StepWalk> walk = WalkOfSteps(steps, cal, *sens);
  if (!walk.ok()) return walk.status();
  Result<UncertaintyContribution> noise = StepNoise(steps, cal, *sens, *walk);
  if (!noise.ok()) return noise.status();
  b.contributions = {*noise, ReferenceRate(steps, *sens, cal, in), Mounting(steps, *sens, cal, in),
                     StepTemperature(steps, *sens, in), StepDrift(*sens, *walk)};
  Combine(&b);
  return b;
}

}  // namespace imucal
