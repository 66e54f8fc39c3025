// As found / as left on simulated devices with known errors, and the decision rules.
#include "core/adjustment.h"

#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/LU>

#include "core/simulator.h"
#include "core/uncertainty.h"
#include "tests/core/simulated_poses.h"

namespace imucal {
namespace {

struct Device {
  ImuErrorModel imu;
  SixPositionCalibration run;
};

Device Calibrated(std::uint64_t seed) {
  Device d{RandomErrorModel(ImuGrade::kMems, seed), {}};
  SixPositionSimulation sim;
  sim.seed = seed;
  std::vector<PositionSummary> poses;
  for (const SimulatedPose& p : SimulateSixPosition(d.imu, sim)) {
    poses.push_back(testing::SummarizePose(p, "pose"));
  }
  SixPositionOptions options;
  options.latitude_deg = sim.latitude_deg;
  Result<SixPositionCalibration> cal = CalibrateSixPosition(poses, options);
  EXPECT_TRUE(cal.ok()) << cal.status().message();
  if (cal.ok()) d.run = *cal;
  return d;
}

// The correction the device's true errors call for, with its accelerometer offset
// moved by `offset_error`: what it was using, as a stored calibration gone stale.
Correction TrueAccel(const ImuErrorModel& imu, const Eigen::Vector3d& offset_error) {
  return {(Eigen::Matrix3d::Identity() + imu.accel_m).inverse(), imu.accel_bias_m_s2 + offset_error};
}
Correction TrueGyro(const ImuErrorModel& imu) {
  return {Eigen::Matrix3d::Identity(), imu.gyro_bias_rad_s};
}

TEST(AdjustmentTest, AsFoundShowsTheErrorOfTheCorrectionInUse) {
  const Device d = Calibrated(21);
  const Eigen::Vector3d stale(0.02, -0.01, 0.005);  // m/s²
  Result<SixPositionCalibration> found =
      CalibrateCorrected(d.run, TrueAccel(d.imu, stale), TrueGyro(d.imu), {});
  ASSERT_TRUE(found.ok()) << found.status().message();
  // x = C (u − b_used) = a + C (b − b_used): the remaining bias is −C·stale.
  const Eigen::Vector3d expected = -TrueAccel(d.imu, stale).matrix * stale;
  // Within 3 standard uncertainties (99.7 %): this test is not the coverage one.
  const UncertaintyBudget u = *SixPositionUncertainty(d.run, {});
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(found->accelerometer.bias[i], expected[i], 3 * u.accelerometer->bias[i]) << i;
    EXPECT_NEAR(found->accelerometer.scale_factor[i], 0, 3 * u.accelerometer->scale_factor[i]) << i;
    EXPECT_NEAR(found->gyroscope.bias[i], 0, 3 * u.gyroscope.bias[i]) << i;
  }
}

TEST(AdjustmentTest, AsLeftWithTheRunsOwnCorrectionHasNoErrorLeft) {
  const Device d = Calibrated(22);
  Result<SixPositionCalibration> left = CalibrateCorrected(
      d.run, d.run.accelerometer.correction, d.run.gyroscope.correction, {});
  ASSERT_TRUE(left.ok()) << left.status().message();
  EXPECT_LT(left->accelerometer.bias.norm(), 1e-9);
  EXPECT_LT(left->accelerometer.scale_factor.norm(), 1e-9);
  EXPECT_LT(left->accelerometer.misalignment.norm(), 1e-9);
  EXPECT_LT(left->gyroscope.bias.norm(), 1e-12);
  // What the least squares could not fit stays: the residuals, through C.
  EXPECT_NEAR(*left->accelerometer.residual_rms_m_s2, *d.run.accelerometer.residual_rms_m_s2,
              0.02 * *d.run.accelerometer.residual_rms_m_s2);
}

// Three devices against one tolerance of 0.01 m/s² on the accelerometer bias:
// one whose stored correction still holds, one whose bias moved past the
// tolerance, one that sits just inside it, within its expanded uncertainty.
TEST(AdjustmentTest, VerdictsOfPassingFailingAndGuardBandDevices) {
  constexpr double kTolerance = 0.01;
  struct Case {
    std::uint64_t seed;
    double stale_x;
    Verdict simple, guarded;
  };
  for (const Case& c : {Case{31, 0.0, Verdict::kPass, Verdict::kPass},
                        Case{32, 0.03, Verdict::kFail, Verdict::kFail},
                        Case{33, 0.0095, Verdict::kPass, Verdict::kConditional}}) {
    const Device d = Calibrated(c.seed);
    const UncertaintyBudget u = *SixPositionUncertainty(d.run, {});
    Result<SixPositionCalibration> found = CalibrateCorrected(
        d.run, TrueAccel(d.imu, {c.stale_x, 0, 0}), TrueGyro(d.imu), {});
    ASSERT_TRUE(found.ok());
    const double value = found->accelerometer.bias.x();
    const double U = kCoverageFactor * u.accelerometer->bias.x();
    ASSERT_GT(U, 1e-3) << "the guard band case needs |value| within U of the tolerance";
    EXPECT_EQ(Judge(value, U, kTolerance, DecisionRule::kSimple), c.simple) << c.seed << " " << value;
    EXPECT_EQ(Judge(value, U, kTolerance, DecisionRule::kGuarded), c.guarded) << c.seed << " " << value;
    Result<SixPositionCalibration> left = CalibrateCorrected(
        d.run, d.run.accelerometer.correction, d.run.gyroscope.correction, {});
    ASSERT_TRUE(left.ok());
    EXPECT_EQ(Judge(left->accelerometer.bias.x(), U, kTolerance, DecisionRule::kGuarded),
              Verdict::kPass);
  }
}

TEST(AdjustmentTest, DecisionRulesAtTheirLimits) {
  EXPECT_EQ(Judge(-0.9, 0.2, 1, DecisionRule::kSimple), Verdict::kPass);
  EXPECT_EQ(Judge(1.0, 0.2, 1, DecisionRule::kSimple), Verdict::kPass);
  EXPECT_EQ(Judge(1.01, 0.2, 1, DecisionRule::kSimple), Verdict::kFail);
  EXPECT_EQ(Judge(0.8, 0.2, 1, DecisionRule::kGuarded), Verdict::kPass);
  EXPECT_EQ(Judge(-0.81, 0.2, 1, DecisionRule::kGuarded), Verdict::kConditional);
  EXPECT_EQ(Judge(1.0, 0.2, 1, DecisionRule::kGuarded), Verdict::kConditional);
  EXPECT_EQ(Judge(1.01, 0.2, 1, DecisionRule::kGuarded), Verdict::kFail);
  EXPECT_EQ(Judge(NAN, 0.2, 1, DecisionRule::kSimple), Verdict::kFail);
  EXPECT_EQ(Judge(0.1, 2, 1, DecisionRule::kGuarded), Verdict::kConditional);  // U > T
  EXPECT_EQ(Worst(Verdict::kPass, Verdict::kConditional), Verdict::kConditional);
  EXPECT_EQ(Worst(Verdict::kFail, Verdict::kConditional), Verdict::kFail);
}

}  // namespace
}  // namespace imucal
