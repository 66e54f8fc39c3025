// The six-position budget against the truth of simulated tests that have every
// error the budget claims to cover: a bias random walk that goes on from pose to
// pose (poses in a random order, 30 s apart, on one clock), gyroscope and
// accelerometer misalignment within ±2 mrad, random headings, a fixture off level,
// a site's gravity off normal gravity; MEMS and tactical grades. The coverage of
// k = 2 must be about 95 % for every reported parameter, and must fall when any
// contribution is left out of the budget.
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/earth.h"
#include "core/simulator.h"
#include "core/uncertainty.h"
#include "tests/core/simulated_poses.h"

namespace imucal {
namespace {

constexpr double kCoverageFixtureDeg = 0.02;
constexpr double kMisalignment = 2e-3;  // rad, the bound of every off-diagonal
constexpr int kCoverageRuns = 200;

// One reported parameter of one run: its error and what each source gave its
// standard uncertainty.
struct ParameterCase {
  std::string parameter;
  double error;
  std::map<std::string, double> contributions;
};

// The grades of issue 29's external check: MEMS (gyroscope white noise 1.2e-3
// rad/s a sample at 100 Hz, walk 3e-5 rad/s/√s) and tactical (2e-6 rad/s a sample);
// the rest as the simulator's grades have them.
ImuErrorModel Imu(ImuGrade grade, std::uint64_t seed) {
  ImuErrorModel imu = RandomErrorModel(grade, seed);
  std::mt19937_64 rng(seed + 101);
  std::uniform_real_distribution<double> m(-kMisalignment, kMisalignment);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (i == j) continue;
      imu.accel_m(i, j) = m(rng);
      imu.gyro_m(i, j) = m(rng);
    }
  }
  if (grade == ImuGrade::kMems) {
    imu.gyro_noise_density = 1.2e-3 / std::sqrt(100.0);
    imu.gyro_bias_walk = 3e-5;
  } else {
    imu.gyro_noise_density = 2e-6 / std::sqrt(100.0);
    imu.gyro_bias_walk = 0;
  }
  return imu;
}

std::vector<ParameterCase> Run(ImuGrade grade, std::uint64_t seed) {
  const ImuErrorModel imu = Imu(grade, seed);
  SixPositionSimulation sim;
  sim.seed = seed;
  sim.session_gap_s = 30;
  sim.tilt_sd_deg = kCoverageFixtureDeg;
  std::mt19937_64 rng(seed + 7);
  sim.gravity_m_s2 = NormalGravity(sim.latitude_deg, 0) +
                     std::normal_distribution<double>(0, kWgs84GravityUncertainty_m_s2)(rng);
  const std::vector<SimulatedPose> simulated = SimulateSixPosition(imu, sim);
  std::vector<PositionSummary> poses;
  Eigen::Vector3d accel_walk = Eigen::Vector3d::Zero(), gyro_walk = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < simulated.size(); ++i) {
    poses.push_back(testing::SummarizePose(simulated[i], "pose" + std::to_string(i)));
    accel_walk += simulated[i].accel_walk_mean_m_s2 / 6;
    gyro_walk += simulated[i].gyro_walk_mean_rad_s / 6;
  }
  SixPositionOptions options;
  options.latitude_deg = sim.latitude_deg;
  Result<SixPositionCalibration> cal = CalibrateSixPosition(poses, options);
  EXPECT_TRUE(cal.ok()) << cal.status().message();
  if (!cal.ok()) return {};
  UncertaintyInputs in;
  in.fixture_deg = kCoverageFixtureDeg;
  in.gyro_misalignment_mrad = kMisalignment * 1e3;
  Result<UncertaintyBudget> budget = SixPositionUncertainty(*cal, in);
  EXPECT_TRUE(budget.ok()) << budget.status().message();
  if (!budget.ok()) return {};

  std::vector<ParameterCase> cases;
  const auto add = [&](const std::string& parameter, double error, auto part) {
    ParameterCase c{parameter, error, {}};
    for (const UncertaintyContribution& u : budget->contributions) {
      if (u.evaluated) c.contributions[u.source] = part(u);
    }
    cases.push_back(c);
  };
  const AccelCalibration& acc = cal->accelerometer;
  const GyroCalibration& gyro = cal->gyroscope;
  const auto accel = [](const UncertaintyContribution& u) {
    return u.accelerometer ? *u.accelerometer : AccelUncertainty{};
  };
  for (int i = 0; i < 3; ++i) {
    add("accelerometer bias", acc.bias[i] - imu.accel_bias_m_s2[i] - accel_walk[i],
        [&](const UncertaintyContribution& u) { return accel(u).bias[i]; });
    add("accelerometer scale factor", acc.scale_factor[i] - imu.accel_m(i, i),
        [&](const UncertaintyContribution& u) { return accel(u).scale_factor[i]; });
    for (int j = 0; j < 3; ++j) {
      if (i == j) continue;
      add("accelerometer misalignment", acc.misalignment(i, j) - imu.accel_m(i, j),
          [&](const UncertaintyContribution& u) { return accel(u).misalignment(i, j); });
    }
    add("gyroscope bias", gyro.bias[i] - imu.gyro_bias_rad_s[i] - gyro_walk[i],
        [&](const UncertaintyContribution& u) { return u.gyroscope.bias[i]; });
    if (gyro.scale_factor) {
      add("gyroscope scale factor", (*gyro.scale_factor)[i] - imu.gyro_m(i, i),
          [&](const UncertaintyContribution& u) {
            return u.gyroscope.scale_factor ? (*u.gyroscope.scale_factor)[i] : 0.0;
          });
    }
  }
  return cases;
}

// The share of each parameter's cases within k = 2 of the budget without `left_out`.
std::map<std::string, double> Coverage(const std::vector<ParameterCase>& cases, const std::string& left_out) {
  std::map<std::string, testing::Coverage> coverage;
  for (const ParameterCase& c : cases) {
    double variance = 0;
    for (const auto& [source, u] : c.contributions) {
      if (source != left_out) variance += u * u;
    }
    coverage[c.parameter].Add(c.error, std::sqrt(variance));
  }
  std::map<std::string, double> fractions;
  for (const auto& [parameter, c] : coverage) fractions[parameter] = c.fraction();
  return fractions;
}

std::vector<ParameterCase> Runs(ImuGrade grade) {
  std::vector<ParameterCase> all;
  for (std::uint64_t seed = 1; seed <= kCoverageRuns; ++seed) {
    const std::vector<ParameterCase> run = Run(grade, seed);
    all.insert(all.end(), run.begin(), run.end());
  }
  return all;
}

// JCGM 100 §6.2: k = 2 covers about 95.45 % of a normal error. Each parameter has
// 600 or 1200 cases; the window 93–97 % is about 2.5 binomial standard deviations.
void ExpectCoverage(ImuGrade grade, const std::vector<ParameterCase>& cases,
                    const std::set<std::string>& parameters) {
  const std::map<std::string, double> all = Coverage(cases, "");
  std::set<std::string> reported;
  for (const auto& [parameter, fraction] : all) {
    std::printf("%-8s %-28s %5.1f %% within U\n", std::string(Name(grade)).c_str(),
                parameter.c_str(), 100 * fraction);
    reported.insert(parameter);
    EXPECT_GE(fraction, 0.93) << Name(grade) << " " << parameter;
    EXPECT_LE(fraction, 0.97) << Name(grade) << " " << parameter;
  }
  EXPECT_EQ(reported, parameters) << Name(grade);
}

// Leaving a source out of the budget takes some parameter of some grade below 93 %.
void ExpectEachContributionNeeded(const std::map<ImuGrade, std::vector<ParameterCase>>& grades) {
  for (const char* source : {"noise", "gravity", "fixture", "in_run_drift", "gyro_misalignment"}) {
    double worst = 1;
    std::string where;
    for (const auto& [grade, cases] : grades) {
      for (const auto& [parameter, fraction] : Coverage(cases, source)) {
        if (fraction < worst) {
          worst = fraction;
          where = std::string(Name(grade)) + " " + parameter;
        }
      }
    }
    EXPECT_LT(worst, 0.93) << "without " << source << " every parameter is still covered; the "
                           << "least is " << where << " at " << worst;
  }
}

TEST(SixPositionCoverageTest, EveryParameterOfBothGradesIsCoveredAndEachContributionCounts) {
  const std::map<ImuGrade, std::vector<ParameterCase>> grades = {{ImuGrade::kMems, Runs(ImuGrade::kMems)},
                                                       {ImuGrade::kTactical, Runs(ImuGrade::kTactical)}};
  const std::set<std::string> accel_and_gyro_bias = {
      "accelerometer bias", "accelerometer misalignment", "accelerometer scale factor",
      "gyroscope bias"};
  std::set<std::string> tactical = accel_and_gyro_bias;
  tactical.insert("gyroscope scale factor");  // observable from the Earth rate
  ExpectCoverage(ImuGrade::kMems, grades.at(ImuGrade::kMems), accel_and_gyro_bias);
  ExpectCoverage(ImuGrade::kTactical, grades.at(ImuGrade::kTactical), tactical);
  ExpectEachContributionNeeded(grades);
}

}  // namespace
}  // namespace imucal
