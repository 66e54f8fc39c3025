#include "core/rate_table.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/simulator.h"
#include "core/units.h"
#include "core/xsens_reader.h"
#include "core/xsens_writer.h"
#include "tests/eigen_matchers.h"

namespace imucal {
namespace {

using testing::IsNear;

// The simulated session as the calibration sees it: each step written, read back
// and summarized. Call it under ASSERT_NO_FATAL_FAILURE.
void Steps(const std::vector<SimulatedRateStep>& session, std::vector<RateStep>* steps) {
  for (std::size_t i = 0; i < session.size(); ++i) {
    const std::string name = "step" + std::to_string(i) + ".txt";
    Result<Recording> rec = ReadXsensText(WriteXsensText(session[i].table, {}), name, {});
    ASSERT_TRUE(rec.ok()) << rec.status().message();
    Result<PositionSummary> summary = SummarizePosition(*rec, RateStepSummaryOptions({}));
    ASSERT_TRUE(summary.ok()) << summary.status().message();
    steps->push_back({*summary, session[i].axis, session[i].rate_deg_s * kRadPerDeg});
  }
}

TEST(RateTableTest, RecoversScaleFactorsMisalignmentAndBiasFromASimulatedSession) {
  for (std::uint64_t seed : {1, 2, 3}) {
    const ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, seed);
    RateTableSimulation sim;
    sim.seed = seed;
    std::vector<RateStep> steps;
    ASSERT_NO_FATAL_FAILURE(Steps(SimulateRateTable(imu, sim), &steps));
    Result<RateTableCalibration> cal = CalibrateRateTable(steps, {});
    ASSERT_TRUE(cal.ok()) << cal.status().message();
    ASSERT_TRUE(cal->full) << cal->full_reason;
    const RateTableCalibration::Full& full = *cal->full;
    // Tolerances: five of the propagated standard errors (white noise, from batch
    // means), plus the bias random walk between steps (σ_walk·√(step time) over the
    // smallest rate, for M; itself, for b).
    const double walk_rad_s = imu.gyro_bias_walk * std::sqrt(2 * sim.seconds);
    const double smallest_rate = sim.rates_deg_s.front() * kRadPerDeg;
    ASSERT_TRUE(full.scale_factor_std_error && full.misalignment_std_error &&
                full.bias_std_error);
    const Eigen::Matrix3d m_se =
        *full.misalignment_std_error + full.scale_factor_std_error->asDiagonal().toDenseMatrix();
    const Eigen::Matrix3d m = full.misalignment + full.scale_factor.asDiagonal().toDenseMatrix();
    const Eigen::Matrix3d m_tolerance =
        (5 * m_se).array() + walk_rad_s / smallest_rate;
    EXPECT_TRUE(IsNear(m, imu.gyro_m, m_tolerance)) << "seed " << seed;
    EXPECT_TRUE(IsNear(full.bias, imu.gyro_bias_rad_s,
                       Eigen::Vector3d((5 * *full.bias_std_error).array() + walk_rad_s)))
        << "seed " << seed;
    // A per-axis line agrees with the full model's diagonal; the ± pairs with it.
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(cal->axes[i]);
      EXPECT_NEAR(cal->axes[i]->scale_factor, imu.gyro_m(i, i), m_tolerance(i, i));
      ASSERT_EQ(cal->axes[i]->pairs.size(), 2u);
      for (const auto& pair : cal->axes[i]->pairs) {
        EXPECT_NEAR(pair.scale_factor, imu.gyro_m(i, i),
                    m_tolerance(i, i) * smallest_rate / pair.rate_rad_s * 2);
      }
      // The simulated gyro is linear and symmetric: both figures are noise.
      ASSERT_TRUE(cal->axes[i]->asymmetry_ppm) << cal->axes[i]->asymmetry_reason;
      EXPECT_LT(std::abs(*cal->axes[i]->asymmetry_ppm), 2e6 * m_tolerance(i, i));
      ASSERT_TRUE(cal->axes[i]->nonlinearity_ppm) << cal->axes[i]->nonlinearity_reason;
      EXPECT_LT(*cal->axes[i]->nonlinearity_ppm, 1e6 * m_tolerance(i, i));
    }
    EXPECT_NEAR(cal->earth_rate_up_rad_s, 7.292115e-5 * std::sin(52.239 * kRadPerDeg), 1e-12);
    for (const RateTableStepResult& s : cal->steps) {
      EXPECT_EQ(s.residual_rad_s.has_value(), s.rate_rad_s != 0);
    }
  }
}

TEST(RateTableTest, AccountsForTheEarthRateAlongTheTableAxis) {
  // No noise: the z bias (smaller than Ω sin φ = 5.8e-5 rad/s) comes out only if
  // the Earth's part is taken off. Tolerances: the files hold 6 decimals of rad/s,
  // a rounding error of up to 5e-7 rad/s on a constant rate.
  ImuErrorModel imu;
  imu.gyro_bias_rad_s = {1e-5, -2e-5, 3e-5};
  imu.gyro_m(2, 2) = 1e-3;
  RateTableSimulation sim;
  sim.rates_deg_s = {10};
  std::vector<RateStep> steps;
  ASSERT_NO_FATAL_FAILURE(Steps(SimulateRateTable(imu, sim), &steps));
  Result<RateTableCalibration> cal = CalibrateRateTable(steps, {});
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  EXPECT_NEAR(cal->full->bias.z(), 3e-5, 1e-6);
  EXPECT_NEAR(cal->full->scale_factor.z(), 1e-3, 5e-7 / (10 * kRadPerDeg));
  EXPECT_NEAR(cal->axes[2]->bias_rad_s, 3e-5, 1e-6);
}

TEST(RateTableTest, OneRateWithoutAStaticStepCannotShowAsymmetryOrNonlinearity) {
  const ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 4);
  RateTableSimulation sim;
  sim.rates_deg_s = {60};
  sim.static_step = false;
  std::vector<RateStep> steps;
  ASSERT_NO_FATAL_FAILURE(Steps(SimulateRateTable(imu, sim), &steps));
  Result<RateTableCalibration> cal = CalibrateRateTable(steps, {});
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  for (int i = 0; i < 3; ++i) {
    EXPECT_FALSE(cal->axes[i]->asymmetry_ppm);
    EXPECT_NE(cal->axes[i]->asymmetry_reason.find("static step"), std::string::npos);
    EXPECT_FALSE(cal->axes[i]->nonlinearity_ppm);
  }
}

TEST(RateTableTest, StepsAboutOneAxisGiveThatAxisButNoFullModel) {
  const ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 5);
  std::vector<RateStep> steps;
  ASSERT_NO_FATAL_FAILURE(Steps(SimulateRateTable(imu, {}), &steps));
  std::erase_if(steps, [](const RateStep& s) { return s.axis.axis != 2; });
  Result<RateTableCalibration> cal = CalibrateRateTable(steps, {});
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  EXPECT_TRUE(cal->axes[2]);
  EXPECT_FALSE(cal->axes[0]);
  EXPECT_FALSE(cal->full);
  EXPECT_EQ(cal->full_reason, "no steps about x, y: the misalignment needs steps about all "
                              "three axes");
}

// A manifest that does not match the data is refused, naming the file.
TEST(RateTableTest, RefusesAManifestThatContradictsTheData) {
  const ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 6);
  RateTableSimulation sim;
  sim.rates_deg_s = {30};
  sim.static_step = false;
  std::vector<RateStep> good;
  ASSERT_NO_FATAL_FAILURE(Steps(SimulateRateTable(imu, sim), &good));
  // Steps: +x at +30, -30; +y at +30, -30; +z at +30, -30 (step0..step5).
  struct Case {
    const char* what;
    std::function<void(std::vector<RateStep>*)> edit;
    std::string message;
  };
  const Case cases[] = {
      {"wrong axis", [](auto* s) { (*s)[4].axis = {1, 1}; },
       "step4.txt: the manifest says +y up at 30 deg/s, but the IMU turned about its z axis at "},
      {"wrong sign", [](auto* s) { (*s)[4].rate_rad_s *= -1; },
       "step4.txt: the manifest says +z up at -30 deg/s, but the IMU turned the other way"},
      {"wrong rate", [](auto* s) { (*s)[4].rate_rad_s *= 3; },
       "step4.txt: the manifest says +z up at 90 deg/s, but the IMU turned at 30"},
      {"one direction", [](auto* s) { s->erase(s->begin() + 5); },
       "axis z: every step turns counterclockwise about +z: the opposite direction is needed"},
      {"axis upside down", [](auto* s) { (*s)[0].axis = {0, -1}; },
       "step0.txt: the manifest says -x up at 30 deg/s, but the IMU turned the other way"},
  };
  for (const Case& c : cases) {
    std::vector<RateStep> steps = good;
    c.edit(&steps);
    Result<RateTableCalibration> cal = CalibrateRateTable(steps, {});
    ASSERT_FALSE(cal.ok()) << c.what;
    EXPECT_EQ(cal.status().message().rfind(c.message, 0), 0u)
        << c.what << ": " << cal.status().message();
  }
  EXPECT_FALSE(CalibrateRateTable({}, {}).ok());
}

}  // namespace
}  // namespace imucal
