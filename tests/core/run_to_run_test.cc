// Run-to-run statistics: repeatability, largest change, drift per day, flags.
#include "core/run_to_run.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/eigen_matchers.h"

namespace imucal {
namespace {

using imucal::testing::IsNear;

RunParameters MakeRun(const std::string& id, double day, double accel_bias_x) {
  RunParameters r;
  r.run_id = id;
  r.recorded_at_unix_s = 1.7e9 + day * 86400;
  r.accel_bias = {accel_bias_x, 0.01, -0.02};
  r.accel_scale_factor = {1e-4, 2e-4, 3e-4};
  r.gyro_bias = {1e-3, 0, 0};
  return r;
}

TEST(RunToRunTest, StatisticsOfKnownSeries) {
  // accel bias x: 0.010, 0.012, 0.017 on days 0, 1, 3.
  Result<RunToRun> d = ComputeRunToRun({MakeRun("a", 0, 0.010), MakeRun("b", 1, 0.012),
                                        MakeRun("c", 3, 0.017)}, {});
  ASSERT_TRUE(d.ok()) << d.status().message();
  const ParameterStats& s = d->accel_bias;
  EXPECT_NEAR(s.mean.x(), 0.013, 1e-15);
  // Sample std: deviations −0.003, −0.001, 0.004 → √(26e-6 / 2).
  EXPECT_NEAR(s.std.x(), std::sqrt(13e-6), 1e-15);
  EXPECT_NEAR(s.max_abs_difference.x(), 0.005, 1e-15);
  // Least-squares slope over days 0, 1, 3: Σ(t − 4/3)(y − ȳ) / Σ(t − 4/3)² = 0.011 / (14/3).
  ASSERT_TRUE(s.drift_per_day.has_value());
  EXPECT_NEAR(s.drift_per_day->x(), 0.033 / 14, 1e-15);
  EXPECT_NEAR(s.std.y(), 0, 1e-15);
  EXPECT_FALSE(d->gyro_scale_factor.has_value());
}

TEST(RunToRunTest, OrdersByRecordedAtAndDiffersConsecutively) {
  Result<RunToRun> d = ComputeRunToRun({MakeRun("late", 5, 0.02), MakeRun("early", 1, 0.01)}, {});
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->differences.size(), 1u);
  EXPECT_EQ(d->differences[0].from_run, "early");
  EXPECT_EQ(d->differences[0].to_run, "late");
  EXPECT_NEAR(d->differences[0].accel_bias.x(), 0.01, 1e-15);
}

TEST(RunToRunTest, WithoutTimesKeepsGivenOrderAndHasNoDriftRate) {
  RunParameters a = MakeRun("a", 0, 0.01), b = MakeRun("b", 0, 0.02);
  a.recorded_at_unix_s.reset();
  Result<RunToRun> d = ComputeRunToRun({b, a}, {});
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->run_ids, (std::vector<std::string>{"b", "a"}));
  EXPECT_FALSE(d->accel_bias.drift_per_day.has_value());
}

TEST(RunToRunTest, FlagsARunOutsideTheToleranceOfTheOthers) {
  DriftOptions o;
  o.accel_bias_tolerance_m_s2 = 0.005;
  Result<RunToRun> d = ComputeRunToRun(
      {MakeRun("a", 0, 0.010), MakeRun("b", 1, 0.011), MakeRun("c", 2, 0.030), MakeRun("d", 3, 0.010)}, o);
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->flags.size(), 1u);
  EXPECT_EQ(d->flags[0].run_id, "c");
  EXPECT_EQ(d->flags[0].parameter, "accelerometer.bias");
  EXPECT_EQ(d->flags[0].axis, 0);
  // Against the median of the others (0.010), not their mean, which c would drag.
  EXPECT_NEAR(d->flags[0].deviation, 0.020, 1e-15);
}

TEST(RunToRunTest, GyroScaleStatisticsOnlyWhenEveryRunHasOne) {
  RunParameters a = MakeRun("a", 0, 0.01), b = MakeRun("b", 1, 0.01);
  a.gyro_scale_factor = Eigen::Vector3d(0.01, 0.02, 0.03);
  b.gyro_scale_factor = Eigen::Vector3d(0.02, 0.02, 0.01);
  Result<RunToRun> d = ComputeRunToRun({a, b}, {});
  ASSERT_TRUE(d.ok());
  ASSERT_TRUE(d->gyro_scale_factor.has_value());
  EXPECT_TRUE(IsNear(d->gyro_scale_factor->max_abs_difference, Eigen::Vector3d(0.01, 0, 0.02),
                     1e-15));
}

TEST(RunToRunTest, NeedsTwoRuns) {
  Result<RunToRun> d = ComputeRunToRun({MakeRun("a", 0, 0.01)}, {});
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().message(), "run-to-run statistics need at least two runs; got 1");
}

}  // namespace
}  // namespace imucal
