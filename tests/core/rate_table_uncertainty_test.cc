// The rate table's uncertainty budget against the errors it claims to cover:
// coverage of the known truth over simulated sessions whose table and mountings
// are off as the budget assumes, and a Monte Carlo propagation of the same input
// distributions through the estimator (JCGM 101:2008).
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/simulator.h"
#include "core/uncertainty.h"
#include "core/units.h"
#include "tests/core/simulated_poses.h"

namespace imucal {
namespace {

using testing::Coverage;

constexpr double kMountingDeg = 0.05;
constexpr double kReferencePpm = 60;

struct Session {
  ImuErrorModel imu;
  std::vector<RateStep> steps;
  RateTableCalibration cal;
  UncertaintyBudget budget;
};

RateTableOptions Options() { return {}; }

UncertaintyInputs Inputs() {
  UncertaintyInputs in;
  in.fixture_deg = kMountingDeg;
  in.reference_rate_ppm = kReferencePpm;
  return in;
}

// A MEMS IMU on a table whose rates are off by N(0, kReferencePpm) and whose three
// mountings are tilted by N(0, kMountingDeg) about each perpendicular.
// With `walk`, the gyroscope's bias walks at that K (rad/s/√s) through the
// whole session, and the truth is the bias's mean over the turning steps' samples.
Session SimulatedSession(std::uint64_t seed, std::optional<double> walk = std::nullopt) {
  Session out;
  out.imu = RandomErrorModel(ImuGrade::kMems, seed);
  if (walk) out.imu.gyro_bias_walk = *walk;
  RateTableSimulation sim;
  sim.continuous_walk = walk.has_value();
  sim.static_step = false;
  sim.seconds = 24;
  sim.rate_hz = 50;
  sim.seed = seed;
  sim.mount_tilt_sd_deg = kMountingDeg;
  std::mt19937_64 rng(seed + 13);
  sim.rate_error = std::normal_distribution<double>(0, kReferencePpm * 1e-6)(rng);
  const std::vector<SimulatedRateStep> session = SimulateRateTable(out.imu, sim);
  double samples = 0;
  for (const SimulatedRateStep& step : session) samples += step.table.columns[0].values.size();
  for (const SimulatedRateStep& step : session) {
    out.imu.gyro_bias_rad_s += step.gyro_walk_mean_rad_s * (step.table.columns[0].values.size() / samples);
  }
  for (std::size_t i = 0; i < session.size(); ++i) {
    out.steps.push_back({testing::SummarizeTable(session[i].table, "step" + std::to_string(i),
                                                 RateStepSummaryOptions({})),
                         session[i].axis, session[i].rate_deg_s * kRadPerDeg});
  }
  Result<RateTableCalibration> cal = CalibrateRateTable(out.steps, Options());
  EXPECT_TRUE(cal.ok() && cal->full) << cal.status().message();
  if (!cal.ok() || !cal->full) return out;
  out.cal = *cal;
  Result<UncertaintyBudget> budget = RateTableUncertainty(out.steps, Options(), out.cal, Inputs());
  EXPECT_TRUE(budget.ok()) << budget.status().message();
  if (budget.ok()) out.budget = *budget;
  return out;
}

// 300 sessions give 900 cases per axis quantity and 1800 misalignments: the
// window 93–97 % is about 2.8 and 3.9 binomial standard deviations either side of
// 95.45 %. Each evaluated contribution counts: without it, some parameter's
// coverage falls below the window.
class RateTableCoverageTest : public ::testing::TestWithParam<std::optional<double>> {};

// Coverage of the bias, scale factor and misalignment, with every contribution or
// without the one at `left_out`.
struct GyroCoverage {
  Coverage bias, scale, misalignment;
  void Add(const Session& s, std::optional<std::size_t> left_out) {
    const RateTableCalibration::Full& f = *s.cal.full;
    const auto u = [&](const auto& pick) {  // the combined, less `left_out`'s
      double v = std::pow(pick(s.budget.gyroscope), 2);
      if (left_out) v -= std::pow(pick(s.budget.contributions[*left_out].gyroscope), 2);
      return std::sqrt(std::max(v, 0.0));
    };
    for (int i = 0; i < 3; ++i) {
      bias.Add(f.bias[i] - s.imu.gyro_bias_rad_s[i], u([&](const GyroUncertainty& g) { return g.bias[i]; }));
      scale.Add(f.scale_factor[i] - s.imu.gyro_m(i, i),
                u([&](const GyroUncertainty& g) { return (*g.scale_factor)[i]; }));
      for (int j = 0; j < 3; ++j) {
        if (i == j) continue;
        misalignment.Add(f.misalignment(i, j) - s.imu.gyro_m(i, j),
                         u([&](const GyroUncertainty& g) { return (*g.misalignment)(i, j); }));
      }
    }
  }
  double Lowest() const { return std::min({bias.fraction(), scale.fraction(), misalignment.fraction()}); }
};

TEST_P(RateTableCoverageTest, ExpandedUncertaintiesCoverTheTruthOfSimulatedSessions) {
  GyroCoverage all;
  std::vector<GyroCoverage> without;
  std::vector<std::string> sources;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    const Session s = SimulatedSession(seed, GetParam());
    ASSERT_TRUE(s.cal.full && s.budget.gyroscope.scale_factor) << "seed " << seed;
    all.Add(s, std::nullopt);
    if (without.empty()) {
      without.resize(s.budget.contributions.size());
      for (const UncertaintyContribution& c : s.budget.contributions) sources.push_back(c.source);
    }
    for (std::size_t c = 0; c < without.size(); ++c) without[c].Add(s, c);
  }
  for (const auto& [name, c] : {std::pair<const char*, Coverage>{"bias", all.bias},
                                {"scale factor", all.scale},
                                {"misalignment", all.misalignment}}) {
    EXPECT_GE(c.fraction(), 0.93) << name << ": " << c.inside << " of " << c.total;
    EXPECT_LE(c.fraction(), 0.97) << name << ": " << c.inside << " of " << c.total;
  }
  // Every contribution but the temperature's (the simulated steps have none) and,
  // without a walk through the session, the walk's.
  for (std::size_t c = 0; c < without.size(); ++c) {
    if (sources[c] == "temperature" || (sources[c] == "in_run_drift" && !GetParam())) continue;
    EXPECT_LT(without[c].Lowest(), 0.93) << "without " << sources[c];
  }
  std::printf("bias %.1f %%, scale factor %.1f %%, misalignment %.1f %% within U\n",
              100 * all.bias.fraction(), 100 * all.scale.fraction(), 100 * all.misalignment.fraction());
}

// Each step's walk from zero (the grade's 3e-6 rad/s/√s: steps on clocks of their
// own, the Birge ratios state it), and issue 29's MEMS walk of 3e-5 rad/s/√s going
// on through the whole session (steps on one clock: the walk's own contribution).
INSTANTIATE_TEST_SUITE_P(Walks, RateTableCoverageTest,
                         ::testing::Values(std::nullopt, std::optional<double>(3e-5)),
                         [](const auto& info) {
                           return std::string(info.param ? "ContinuingWalk" : "WalkPerStep");
                         });

// JCGM 101 §7: each step's means from N(mean, its standard error), one relative
// error of every rate from N(0, u_r), each mounting's tilt about each perpendicular
// from N(0, u_θ) (moving its steps' means by ω θ (I + M) e_a); the spread of the
// refits against the budget's combined standard uncertainties.
TEST(RateTableUncertaintyTest, MonteCarloPropagationAgreesWithTheBudget) {
  const Session s = SimulatedSession(21);
  ASSERT_TRUE(s.cal.full);
  const RateTableCalibration::Full& f = *s.cal.full;
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity() + f.misalignment;
  k.diagonal() += f.scale_factor;
  // The budget's noise is the fit's standard errors scaled by each row's Birge
  // ratio: the draws use the same.
  Eigen::Vector3d chi2 = Eigen::Vector3d::Zero();
  int turning = 0;
  for (std::size_t r = 0; r < s.steps.size(); ++r) {
    ASSERT_TRUE(s.cal.steps[r].residual_rad_s);
    ++turning;
    for (int j = 0; j < 3; ++j) {
      chi2[j] += std::pow((*s.cal.steps[r].residual_rad_s)[j] /
                              *s.steps[r].summary.channels[3 + j].std_error, 2);
    }
  }
  const Eigen::Vector3d birge = (chi2 / (turning - 4)).cwiseSqrt().cwiseMax(1.0);
  std::mt19937_64 rng(2025);
  std::normal_distribution<double> unit(0, 1);
  constexpr int kDraws = 10000;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero(), sum2 = sum;  // (I + M) − I, by entry
  Eigen::Vector3d bias_sum = Eigen::Vector3d::Zero(), bias_sum2 = bias_sum;
  for (int d = 0; d < kDraws; ++d) {
    const double rate_error = kReferencePpm * 1e-6 * unit(rng);
    Eigen::Matrix<double, 3, 6> tilt;  // per mounting (Orientation index), per axis
    for (int m = 0; m < 6; ++m) {
      for (int a = 0; a < 3; ++a) tilt(a, m) = kMountingDeg * kRadPerDeg * unit(rng);
    }
    std::vector<RateStep> steps = s.steps;
    for (RateStep& step : steps) {
      const int i = step.axis.axis;
      const double omega = step.axis.sign * (step.rate_rad_s + s.cal.earth_rate_up_rad_s);
      Eigen::Vector3d move = k.col(i) * step.axis.sign * step.rate_rad_s * rate_error;
      for (int a = 0; a < 3; ++a) {
        if (a != i) move += k.col(a) * omega * tilt(a, step.axis.index());
      }
      for (int j = 0; j < 3; ++j) {
        ChannelSummary& ch = step.summary.channels[3 + j];
        ch.mean += move[j] + *ch.std_error * birge[j] * unit(rng);
      }
    }
    Result<RateTableCalibration> r = CalibrateRateTable(steps, Options());
    ASSERT_TRUE(r.ok() && r->full) << r.status().message();
    Eigen::Matrix3d m = r->full->misalignment;
    m.diagonal() = r->full->scale_factor;
    sum += m;
    sum2 += m.cwiseAbs2();
    bias_sum += r->full->bias;
    bias_sum2 += r->full->bias.cwiseAbs2();
  }
  const auto sd = [&](double s1, double s2) {
    return std::sqrt((s2 - s1 * s1 / kDraws) / (kDraws - 1));
  };
  const GyroUncertainty& u = s.budget.gyroscope;
  // 10000 draws estimate a standard deviation to 0.7 %; 3 % allows for that.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(sd(bias_sum[i], bias_sum2[i]) / u.bias[i], 1, 0.03) << "bias " << i;
    EXPECT_NEAR(sd(sum(i, i), sum2(i, i)) / (*u.scale_factor)[i], 1, 0.03) << "scale " << i;
    for (int j = 0; j < 3; ++j) {
      if (i == j) continue;
      EXPECT_NEAR(sd(sum(i, j), sum2(i, j)) / (*u.misalignment)(i, j), 1, 0.03)
          << "misalignment " << i << j;
    }
  }
}

// Steps turning counterclockwise 1 °C warmer and clockwise 1 °C cooler than their
// mean: a bias coefficient bounded by ±c (u = c/√3) reads as a scale factor of
// u Σ|ω| / Σω² over the axis's steps (equal weights).
TEST(RateTableUncertaintyTest, TemperatureContributionFollowsTheStepsTemperatures) {
  Session s = SimulatedSession(4);
  ASSERT_TRUE(s.cal.full);
  UncertaintyInputs in = Inputs();
  Result<UncertaintyBudget> none = RateTableUncertainty(s.steps, Options(), s.cal, in);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->contributions[3].evaluated);
  EXPECT_NE(none->contributions[3].basis.find("no temperature"), std::string::npos);
  for (RateStep& step : s.steps) {
    step.summary.temperature_c = 30 + (step.rate_rad_s * step.axis.sign > 0 ? 1 : -1);
    for (int j = 0; j < 3; ++j) step.summary.channels[3 + j].std_error = 1e-4;
  }
  Result<RateTableCalibration> cal = CalibrateRateTable(s.steps, Options());
  ASSERT_TRUE(cal.ok());
  Result<UncertaintyBudget> no_coefficient = RateTableUncertainty(s.steps, Options(), *cal, in);
  ASSERT_TRUE(no_coefficient.ok());
  EXPECT_FALSE(no_coefficient->contributions[3].evaluated);
  EXPECT_NE(no_coefficient->contributions[3].basis.find("no bias temperature coefficient"),
            std::string::npos);
  in.gyro_bias_tempco_rad_s_per_c = 1e-4;
  Result<UncertaintyBudget> b = RateTableUncertainty(s.steps, Options(), *cal, in);
  ASSERT_TRUE(b.ok());
  const UncertaintyContribution& t = b->contributions[3];
  ASSERT_EQ(t.source, "temperature");
  ASSERT_TRUE(t.evaluated && t.gyroscope.scale_factor);
  for (int i = 0; i < 3; ++i) {
    double abs_sum = 0, square_sum = 0;
    for (const RateStep& step : s.steps) {
      if (step.axis.axis != i) continue;
      const double omega = step.axis.sign * (step.rate_rad_s + cal->earth_rate_up_rad_s);
      abs_sum += std::abs(omega);
      square_sum += omega * omega;
    }
    const double expected = 1e-4 / std::sqrt(3.0) * abs_sum / square_sum;
    EXPECT_NEAR((*t.gyroscope.scale_factor)[i], expected, 0.01 * expected) << i;
  }
}

TEST(RateTableUncertaintyTest, NoBudgetWithoutAFullModelOrStandardErrors) {
  Session s = SimulatedSession(6);
  RateTableCalibration partial = s.cal;
  partial.full.reset();
  partial.full_reason = "no steps about y";
  Result<UncertaintyBudget> b = RateTableUncertainty(s.steps, Options(), partial, Inputs());
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("no steps about y"), std::string::npos);
  RateTableCalibration no_se = s.cal;
  no_se.full->scale_factor_std_error.reset();
  b = RateTableUncertainty(s.steps, Options(), no_se, Inputs());
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("standard errors"), std::string::npos);
  UncertaintyInputs bad = Inputs();
  bad.reference_rate_ppm = -1;
  EXPECT_NE(RateTableUncertainty(s.steps, Options(), s.cal, bad).status().message().find(
                "field reference_rate_uncertainty_ppm: -1 is outside 0 to 10000"),
            std::string::npos);
}

}  // namespace
}  // namespace imucal
