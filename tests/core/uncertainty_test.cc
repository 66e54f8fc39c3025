// The six-position uncertainty budget's parts: a Monte Carlo propagation of the
// noise, gravity and fixture distributions through the estimator (JCGM 101:2008),
// the temperature contribution, and the cases without a budget. Its coverage of
// simulated truth is six_position_coverage_test.cc.
#include "core/uncertainty.h"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/earth.h"
#include "core/simulator.h"
#include "tests/core/simulated_poses.h"

namespace imucal {
namespace {

constexpr double kFixtureDeg = 0.05;

struct Simulated {
  ImuErrorModel imu;
  SixPositionCalibration cal;
  UncertaintyBudget budget;
};

// A MEMS IMU on a fixture whose poses are off level by N(0, kFixtureDeg) about each
// axis, at a site whose true gravity differs from normal gravity by N(0, u_g).
Simulated SimulatedRun(std::uint64_t seed) {
  Simulated out;
  out.imu = RandomErrorModel(ImuGrade::kMems, seed);
  SixPositionSimulation sim;
  sim.seconds = 20;
  sim.seed = seed;
  sim.tilt_sd_deg = kFixtureDeg;
  std::mt19937_64 rng(seed + 7);
  sim.gravity_m_s2 = NormalGravity(sim.latitude_deg, 0) +
                     std::normal_distribution<double>(0, kWgs84GravityUncertainty_m_s2)(rng);
  std::vector<PositionSummary> poses;
  const std::vector<SimulatedPose> simulated = SimulateSixPosition(out.imu, sim);
  for (std::size_t i = 0; i < simulated.size(); ++i) {
    poses.push_back(testing::SummarizePose(simulated[i], "pose" + std::to_string(i)));
  }
  SixPositionOptions options;
  options.latitude_deg = sim.latitude_deg;
  Result<SixPositionCalibration> cal = CalibrateSixPosition(poses, options);
  EXPECT_TRUE(cal.ok()) << cal.status().message();
  if (!cal.ok()) return out;
  out.cal = *cal;
  UncertaintyInputs in;
  in.fixture_deg = kFixtureDeg;
  Result<UncertaintyBudget> budget = SixPositionUncertainty(out.cal, in);
  EXPECT_TRUE(budget.ok()) << budget.status().message();
  if (budget.ok()) out.budget = *budget;
  return out;
}

// JCGM 101 §7: draw the inputs from their distributions (each pose mean from
// N(mean, its standard error), the gravity from N(g, u_g), each pose's tilt about
// each level axis from N(0, u_θ)), run the calibration on every draw, and compare
// the spread of its outputs with the budget's combined standard uncertainties.
TEST(UncertaintyTest, MonteCarloPropagationAgreesWithTheBudget) {
  const Simulated s = SimulatedRun(11);
  const SixPositionCalibration& cal = s.cal;
  const double g = cal.gravity_m_s2, theta = kFixtureDeg * kRadPerDeg;
  Eigen::Matrix3d I_M = Eigen::Matrix3d::Identity() + cal.accelerometer.misalignment;
  I_M.diagonal() += cal.accelerometer.scale_factor;
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> unit(0, 1);
  constexpr int kDraws = 20000;
  Eigen::Matrix<double, 3, 4> sum = Eigen::Matrix<double, 3, 4>::Zero(), sum2 = sum;
  Eigen::Vector3d gyro_sum = Eigen::Vector3d::Zero(), gyro_sum2 = gyro_sum;
  for (int d = 0; d < kDraws; ++d) {
    std::vector<PositionSummary> poses;
    for (const CalibratedPosition& p : cal.positions) {
      PositionSummary ps = p.summary;
      ps.label = p.orientation;
      Eigen::Vector3d du = Eigen::Vector3d::Zero();
      for (int a = 0; a < 3; ++a) {
        if (a != p.orientation.axis) du += g * theta * unit(rng) * I_M.col(a);
      }
      for (int c = 0; c < kChannelCount; ++c) {
        ps.channels[c].mean += *ps.channels[c].std_error * unit(rng) + (c < 3 ? du[c] : 0);
      }
      poses.push_back(ps);
    }
    SixPositionOptions options;
    options.latitude_deg = cal.latitude_deg;
    options.gravity_m_s2 = g + kWgs84GravityUncertainty_m_s2 * unit(rng);
    Result<SixPositionCalibration> r = CalibrateSixPosition(poses, options);
    ASSERT_TRUE(r.ok()) << r.status().message();
    Eigen::Matrix<double, 3, 4> x;
    x << r->accelerometer.misalignment, r->accelerometer.bias;
    x.leftCols<3>().diagonal() = r->accelerometer.scale_factor;
    sum += x;
    sum2 += x.cwiseAbs2();
    gyro_sum += r->gyroscope.bias;
    gyro_sum2 += r->gyroscope.bias.cwiseAbs2();
  }
  const auto sd = [&](double s1, double s2) {
    return std::sqrt((s2 - s1 * s1 / kDraws) / (kDraws - 1));
  };
  // What the draws propagate: the budget's noise, gravity and fixture parts.
  AccelUncertainty u;
  for (const UncertaintyContribution& c : s.budget.contributions) {
    if (c.source != "noise" && c.source != "gravity" && c.source != "fixture") continue;
    u.bias += c.accelerometer->bias.cwiseAbs2();
    u.scale_factor += c.accelerometer->scale_factor.cwiseAbs2();
    u.misalignment += c.accelerometer->misalignment.cwiseAbs2();
  }
  u.bias = u.bias.cwiseSqrt();
  u.scale_factor = u.scale_factor.cwiseSqrt();
  u.misalignment = u.misalignment.cwiseSqrt();
  for (int i = 0; i < 3; ++i) {
    // 20000 draws estimate a standard deviation to 0.5 %; 3 % allows for that.
    EXPECT_NEAR(sd(sum(i, 3), sum2(i, 3)) / u.bias[i], 1, 0.03) << "bias " << i;
    EXPECT_NEAR(sd(sum(i, i), sum2(i, i)) / u.scale_factor[i], 1, 0.03) << "scale " << i;
    for (int j = 0; j < 3; ++j) {
      if (i == j) continue;
      EXPECT_NEAR(sd(sum(i, j), sum2(i, j)) / u.misalignment(i, j), 1, 0.03)
          << "misalignment " << i << j;
    }
  }
  // The Monte Carlo leaves out the fixture's tiny Earth-rate term on the gyroscope.
  const UncertaintyContribution& noise = s.budget.contributions[0];
  ASSERT_EQ(noise.source, "noise");
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(sd(gyro_sum[i], gyro_sum2[i]) / noise.gyroscope.bias[i], 1, 0.03) << "gyro " << i;
  }
}

TEST(UncertaintyTest, TemperatureContributionFollowsThePosesTemperatures) {
  Simulated s = SimulatedRun(3);
  const double temps[6] = {20, 22, 24, 26, 28, 30};  // +x..−z
  for (int p = 0; p < 6; ++p) s.cal.positions[p].summary.temperature_c = temps[p];
  s.cal.temperature_c = 25;
  UncertaintyInputs in;
  Result<UncertaintyBudget> none = SixPositionUncertainty(s.cal, in);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->contributions[3].evaluated);
  EXPECT_NE(none->contributions[3].basis.find("no bias temperature coefficients"), std::string::npos);
  in.accel_bias_tempco_m_s2_per_c = 1e-3;
  in.gyro_bias_tempco_rad_s_per_c = 1e-4;
  Result<UncertaintyBudget> b = SixPositionUncertainty(s.cal, in);
  ASSERT_TRUE(b.ok());
  const UncertaintyContribution& t = b->contributions[3];
  ASSERT_TRUE(t.evaluated);
  // A linear coefficient leaves the least-squares bias, the mean over the poses,
  // at the run's mean temperature: no contribution. A scale factor sees the 2 °C
  // between its up and down poses, (c/√3)·2/(2g).
  EXPECT_NEAR(t.accelerometer->bias.norm(), 0, 1e-15);
  EXPECT_NEAR(t.accelerometer->scale_factor[0], 1e-3 / std::sqrt(3.0) * 2 / (2 * s.cal.gravity_m_s2),
              1e-12);
  // The gyroscope's up/down mean of +x (20, 22 °C) sits 4 °C below the run's 25.
  EXPECT_NEAR(t.gyroscope.bias[0], 1e-4 / std::sqrt(3.0) * 4, 1e-12);
  EXPECT_NEAR(t.gyroscope.bias[2], 1e-4 / std::sqrt(3.0) * 4, 1e-12);
}

TEST(UncertaintyTest, NoBudgetWithoutStandardErrorsOrInSeedMode) {
  Simulated s = SimulatedRun(5);
  SixPositionCalibration seed = s.cal;
  seed.mode = Mode::kSeed;
  EXPECT_EQ(SixPositionUncertainty(seed, {}).status().code(), StatusCode::kInvalidInput);
  SixPositionCalibration no_se = s.cal;
  no_se.accelerometer.bias_std_error.reset();
  Result<UncertaintyBudget> b = SixPositionUncertainty(no_se, {});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("standard errors"), std::string::npos);
  UncertaintyInputs bad;
  bad.fixture_deg = -1;
  EXPECT_NE(SixPositionUncertainty(s.cal, bad).status().message().find("fixture"),
            std::string::npos);
}

}  // namespace
}  // namespace imucal
