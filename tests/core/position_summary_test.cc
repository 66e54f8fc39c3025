// Per-pose statistics and the static-pose checks.
#include "core/position_summary.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace imucal {
namespace {

// A static +z-up recording with white noise of σ on every channel; `shape(t)`
// adds to the accelerometer x channel.
template <typename Shape>
Recording Static(std::size_t n, double sigma, Shape shape, std::uint64_t seed = 7) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  Recording r;
  r.source = "pose.txt";
  for (std::size_t i = 0; i < n; ++i) {
    const double t = i * 0.01;
    r.time_s.push_back(t);
    const double f[6] = {shape(t), 0, 9.81, 0, 0, 0};
    for (int c = 0; c < 6; ++c) r.channels[c].push_back(f[c] + noise(rng));
  }
  return r;
}

TEST(PositionSummaryTest, MeansStdAndStdErrorOfWhiteNoise) {
  const double sigma = 0.01;
  const std::size_t n = 20000;
  Result<PositionSummary> s = SummarizePosition(Static(n, sigma, [](double) { return 0.0; }), {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  const ChannelSummary& z = s->channels[2];
  // The Z-score filter keeps about 98.8 % of Gaussian samples, so σ/√n is the scale.
  const double se = sigma / std::sqrt(double(n));
  EXPECT_NEAR(z.mean, 9.81, 5 * se);
  EXPECT_NEAR(*z.std, sigma * 0.93, sigma * 0.03);  // σ of a normal truncated at 2.5 σ
  // Batch means with 20 batches: the estimate has 19 degrees of freedom, ±16 % (1σ).
  EXPECT_GT(*z.std_error, 0.5 * se);
  EXPECT_LT(*z.std_error, 1.5 * se);
  EXPECT_GT(z.outliers_removed, n / 200);
  EXPECT_LT(z.outliers_removed, n / 40);
}

TEST(PositionSummaryTest, StdErrorGrowsWithSlowDriftWhereSigmaOverRootNDoesNot) {
  // A slow sine of 0.01 m/s² amplitude over 200 s makes samples correlated: the
  // naive σ/√n (7e-5) understates the uncertainty of the mean.
  const std::size_t n = 20000;
  Result<PositionSummary> s = SummarizePosition(
      Static(n, 0.01, [](double t) { return 0.01 * std::sin(2 * 3.14159265 * t / 200); }), {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  const ChannelSummary& x = s->channels[0];
  EXPECT_GT(*x.std_error, 3 * *x.std / std::sqrt(double(*x.samples)));
}

TEST(PositionSummaryTest, RejectsATurnDuringTheRecording) {
  // Halfway through, the IMU tips 10 degrees about y: x picks up g sin(10°). The
  // mean direction lies halfway, 4.9° from the first window's.
  Result<PositionSummary> s = SummarizePosition(
      Static(6000, 0.01, [](double t) { return t > 30 ? 9.81 * std::sin(0.1745) : 0.0; }), {});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("pose.txt: the IMU moved: in 0.0-6.0 s the specific "
                                      "force points 4.9"),
            std::string::npos)
      << s.status().message();
}

TEST(PositionSummaryTest, RejectsShaking) {
  Result<PositionSummary> s = SummarizePosition(Static(6000, 1.0, [](double) { return 0.0; }), {});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("pose.txt: |specific force| varies by"), std::string::npos)
      << s.status().message();
}

TEST(PositionSummaryTest, RejectsGyroTurningOrInDegreesPerSecond) {
  Recording r = Static(6000, 0.001, [](double) { return 0.0; });
  for (double& w : r.channels[5]) w += 0.5;  // 0.5 deg/s read as rad/s
  Result<PositionSummary> s = SummarizePosition(r, {});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("the gyroscope reads 0.5 rad/s on average"),
            std::string::npos)
      << s.status().message();
  EXPECT_NE(s.status().message().find("gyro_unit=deg/s"), std::string::npos);
}

TEST(PositionSummaryTest, RejectsChannelWithTooFewValues) {
  Recording r = Static(100, 0.01, [](double) { return 0.0; });
  for (std::size_t i = 5; i < r.size(); ++i) r.channels[4][i] = std::nan("");
  r.missing[4] = r.size() - 5;  // as the reader counts them
  Result<PositionSummary> s = SummarizePosition(r, {});
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().message(),
            "pose.txt: column Gyr_Y has 5 usable samples (95 missing, 0 outliers) of 100; at least "
            "10 are needed for a mean and its standard error");
}

TEST(PositionSummaryTest, RejectsNegativeOutlierThreshold) {
  SummaryOptions o;
  o.outlier_threshold = -1;
  Result<PositionSummary> s = SummarizePosition(Static(100, 0.01, [](double) { return 0.0; }), o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("outlier_threshold"), std::string::npos);
}

}  // namespace
}  // namespace imucal
