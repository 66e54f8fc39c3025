#include "core/multi_position.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/simulator.h"
#include "tests/eigen_matchers.h"
#include "tests/file_helpers.h"

namespace imucal {
namespace {

using testing::IsNear;

// Every estimate within five of its propagated standard errors of the truth (the
// gyroscope's bias: σ/√n of the initial period).
void ExpectRecovered(const TedaldiTriad& est, const TedaldiTriad& truth, const char* what) {
  ASSERT_TRUE(est.scale_std_error && est.bias_std_error) << what;
  EXPECT_TRUE(IsNear(est.scale, truth.scale, Eigen::Vector3d(5 * *est.scale_std_error))) << what;
  EXPECT_TRUE(IsNear(est.bias, truth.bias, Eigen::Vector3d(5 * *est.bias_std_error))) << what;
  ASSERT_EQ(est.misalignment.size(), truth.misalignment.size()) << what;
  for (std::size_t k = 0; k < est.misalignment.size(); ++k) {
    EXPECT_NEAR(est.misalignment[k], truth.misalignment[k], 5 * est.misalignment_std_error[k])
        << what << " angle " << k;
  }
  EXPECT_TRUE(IsNear(est.correction.matrix, truth.correction.matrix,
                     (est.correction.matrix.cwiseAbs().maxCoeff() * 2e-3)))
      << what;
}

TEST(MultiPositionTest, RecoversBothSensorsFromSimulatedRecordingsInSiAndCounts) {
  for (bool counts : {false, true}) {
    for (int poses : {20, 30, 40}) {
      MultiPositionSimulation sim;
      sim.counts = counts;
      sim.poses = poses;
      sim.seed = poses + counts;
      const SimulatedMultiPosition s = SimulateMultiPosition(sim);
      MultiPositionOptions options;
      options.accel_in_si = options.gyro_in_si = !counts;
      Result<MultiPositionCalibration> cal = CalibrateMultiPosition(s.accel, s.gyro, options);
      ASSERT_TRUE(cal.ok()) << cal.status().message();
      SCOPED_TRACE(std::string(counts ? "counts, " : "SI, ") + std::to_string(poses) + " poses");
      // The poses and the initial period are found (the threshold with the lowest
      // residual may leave out a few; random poses may fall within 10 degrees of
      // each other, so distinct ones are fewer).
      EXPECT_LE(cal->intervals.size(), static_cast<std::size_t>(poses + 1));
      EXPECT_GE(cal->intervals.size(), static_cast<std::size_t>(poses * 3 / 4));
      EXPECT_GE(cal->distinct_orientations, 9);
      ExpectRecovered(cal->accelerometer, s.accel_truth, "accelerometer");
      ExpectRecovered(cal->gyroscope, s.gyro_truth, "gyroscope");
      // Residuals at the noise level: interval means of 0.01 m/s² noise.
      EXPECT_LT(cal->accelerometer.residual_rms, 2e-3);
      EXPECT_LT(cal->gyroscope.residual_rms, 3e-3);
    }
  }
}

TEST(MultiPositionTest, CalibratesTheRealImuTkRecordingToItsNominalSensitivities) {
  std::string acc_path, gyro_path;
  ASSERT_NO_FATAL_FAILURE(testing::SharedData("imu_tk/xsens_acc.mat", &acc_path));
  ASSERT_NO_FATAL_FAILURE(testing::SharedData("imu_tk/xsens_gyro.mat", &gyro_path));
  const std::string a = testing::Slurp(acc_path), g = testing::Slurp(gyro_path);
  Result<TriaxialSeries> accel = ReadTriaxialText(a, "xsens_acc.mat", 1);
  Result<TriaxialSeries> gyro = ReadTriaxialText(g, "xsens_gyro.mat", 1);
  ASSERT_TRUE(accel.ok() && gyro.ok());
  Result<MultiPositionCalibration> cal = CalibrateMultiPosition(*accel, *gyro, {});
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  EXPECT_GE(cal->distinct_orientations, 9);
  EXPECT_GE(cal->intervals.size(), 30u);  // about 37 poses, and the initial period
  // ../shared/data/README.md: about 415 counts per m/s², 4770 per rad/s, zero near 32768.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(1 / cal->accelerometer.scale[i], 415, 10) << i;
    EXPECT_NEAR(1 / cal->gyroscope.scale[i], 4770, 50) << i;
    EXPECT_NEAR(cal->accelerometer.bias[i], 32768, 1000) << i;
  }
  EXPECT_LT(cal->accelerometer.residual_rms, 5e-3);  // m/s², at ~1 count of noise
  EXPECT_LT(cal->gyroscope.residual_rms, 0.03);      // rad
}

TEST(MultiPositionTest, RefusesTooFewPosesMotionWithoutRestAndAWrongUnit) {
  MultiPositionSimulation few;
  few.poses = 6;
  SimulatedMultiPosition s = SimulateMultiPosition(few);
  Result<MultiPositionCalibration> cal = CalibrateMultiPosition(s.accel, s.gyro, {});
  ASSERT_FALSE(cal.ok());
  EXPECT_NE(cal.status().message().find("distinct orientations"), std::string::npos)
      << cal.status().message();
  EXPECT_NE(cal.status().message().find("the method needs at least 9"), std::string::npos);

  MultiPositionSimulation restless;
  restless.pose_min_s = restless.pose_max_s = 0;  // one rotation after another
  restless.move_s = 3;
  s = SimulateMultiPosition(restless);
  cal = CalibrateMultiPosition(s.accel, s.gyro, {});
  ASSERT_FALSE(cal.ok());
  EXPECT_NE(cal.status().message().find("never stops moving"), std::string::npos)
      << cal.status().message();

  MultiPositionSimulation counts;
  counts.counts = true;
  s = SimulateMultiPosition(counts);
  MultiPositionOptions si;
  si.accel_in_si = si.gyro_in_si = true;  // the user said m/s2, rad/s
  cal = CalibrateMultiPosition(s.accel, s.gyro, si);
  ASSERT_FALSE(cal.ok());
  EXPECT_NE(cal.status().message().find("the accelerometer readings do not match their unit"),
            std::string::npos)
      << cal.status().message();
  EXPECT_NE(cal.status().message().find("--accel-unit counts"), std::string::npos);

  MultiPositionOptions long_init;
  long_init.init_static_s = 60;  // the simulated recording is still for 50 s only
  s = SimulateMultiPosition({});
  cal = CalibrateMultiPosition(s.accel, s.gyro, long_init);
  ASSERT_FALSE(cal.ok());
  EXPECT_NE(cal.status().message().find("not still during the first 60.0 s"), std::string::npos)
      << cal.status().message();
}

}  // namespace
}  // namespace imucal
