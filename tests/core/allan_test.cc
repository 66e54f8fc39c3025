#include "core/allan.h"

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "tests/core/noise_streams.h"

namespace imucal {
namespace {

using testing::WhiteAndWalk;

// NIST SP 1065 pp. 107-108 (../shared/reference/nist-sp1065-nbs14.md): the
// 1000-point set, generated, as frequency data with tau0 = 1 s.
std::vector<double> Nbs14ThousandPoints() {
  std::vector<double> y;
  std::uint64_t n = 1234567890;
  for (int i = 0; i < 1000; ++i) {
    y.push_back(static_cast<double>(n) / 2147483647.0);
    n = 16807 * n % 2147483647;
  }
  return y;
}

void ExpectRelative(double actual, double expected, const char* what) {
  EXPECT_NEAR(actual / expected, 1.0, 1e-4) << what << ": " << actual << " vs " << expected;
}

TEST(AllanTest, ReproducesTheNistThousandPointValues) {
  const std::vector<double> y = Nbs14ThousandPoints();
  ASSERT_DOUBLE_EQ(y[0], 0.5748904731939036);
  const std::vector<double> x = PhaseFromRate(y, 1.0);
  const struct {
    std::int64_t m;
    double adev, oadev;
  } published[] = {{1, 2.922319e-01, 2.922319e-01},
                   {10, 9.965736e-02, 9.159953e-02},
                   {100, 3.897804e-02, 3.241343e-02}};
  for (const auto& p : published) {
    ExpectRelative(AllanDeviation(x, 1.0, p.m), p.adev, "ADEV");
    ExpectRelative(OverlappingAllanDeviation(x, 1.0, p.m), p.oadev, "OADEV");
  }
}

TEST(AllanTest, ReproducesTheNistTenPointValues) {
  const std::vector<double> x = {0.00000,  103.11111, 123.22222, 157.33333, 166.44444,
                                 48.55555, -96.33333, -2.22222,  111.88889, 0.00000};
  ExpectRelative(AllanDeviation(x, 1.0, 1), 91.22945, "ADEV tau=1");
  ExpectRelative(AllanDeviation(x, 1.0, 2), 115.8082, "ADEV tau=2");
  ExpectRelative(OverlappingAllanDeviation(x, 1.0, 1), 91.22945, "OADEV tau=1");
  ExpectRelative(OverlappingAllanDeviation(x, 1.0, 2), 85.95287, "OADEV tau=2");
  // The same set as 9 frequency points (first differences) gives the same values.
  std::vector<double> y;
  for (std::size_t i = 0; i + 1 < x.size(); ++i) y.push_back(x[i + 1] - x[i]);
  ExpectRelative(OverlappingAllanDeviation(PhaseFromRate(y, 1.0), 1.0, 2), 85.95287,
                 "OADEV of frequency, tau=2");
}

TEST(AllanTest, ClusterSizesIncludeEveryOctaveAndLeaveATerm) {
  const std::vector<std::int64_t> sizes = AllanClusterSizes(100001);
  for (std::int64_t m = 1; m <= 50000; m *= 2) {
    EXPECT_NE(std::find(sizes.begin(), sizes.end(), m), sizes.end()) << m;
  }
  EXPECT_TRUE(std::is_sorted(sizes.begin(), sizes.end()));
  EXPECT_EQ(std::adjacent_find(sizes.begin(), sizes.end()), sizes.end());
  EXPECT_LE(sizes.back(), 50000);
  EXPECT_GE(sizes.size(), 50u);  // 16 octaves and 10 sizes per decade, some shared
  EXPECT_TRUE(AllanClusterSizes(2).empty());
}

// The least relative standard deviation of any unbiased estimate of K from `seconds`
// of rate samples with white noise n and random walk k (the Cramér–Rao bound of
// Whittle's likelihood; rate PSD S(f) = 2n² + k²/(2π²f²), the random-walk share
// r(f) = 1/(1 + (f/f_c)²) with f_c = k/(2πn)): Var(K²) >= K⁴ / Σ r(j/T)², so
// sd(K)/K >= 1 / (2 √Σ r²). Sample rate hardly matters: the sum is over f < f_c.
double WalkBound(double n, double k, double seconds, double tau0_s) {
  const double f_c = k / (2 * std::numbers::pi * n);
  double sum = 0;
  for (double j = 1; j <= seconds / tau0_s / 2; ++j) {
    const double r = 1 / (1 + std::pow(j / seconds / f_c, 2));
    sum += r * r;
  }
  return 1 / (2 * std::sqrt(sum));
}

// The 68 % intervals of N and K hold the truth about 68 % of the time: over 40
// simulated 3-hour recordings, between 50 % and 85 % (±2.4σ of the binomial), and
// no estimate is further than three interval widths from it. K's errors over its
// standard uncertainty (half its interval) have an RMS near 1: between 0.7 and 1.4
// (about ±3σ for 40 values), the check of the fit's correlation factor. And K's
// RMS relative error is within 1.4 times the least any estimate can have: 1.27
// times (0.086) here, where K read from one point of the curve was 1.51 (0.103).
TEST(AllanTest, RecoversWhiteNoiseAndRandomWalkWithinTheirIntervals) {
  const double n_true = 0.005, k_true = 2e-4, tau0_s = 0.1;
  int n_inside = 0, k_inside = 0;
  double k_z2 = 0, k_relative2 = 0;
  constexpr int kRecordings = 40;
  for (int seed = 1; seed <= kRecordings; ++seed) {
    const std::vector<double> y = WhiteAndWalk(n_true, k_true, tau0_s, 108000, seed);
    Result<AllanAnalysis> a = AnalyzeAllan(y, tau0_s, "simulated");
    ASSERT_TRUE(a.ok()) << a.status().message();
    const NoiseTerm& n = a->random_walk;
    const NoiseTerm& k = a->rate_random_walk;
    ASSERT_TRUE(n.resolved) << n.reason;
    ASSERT_TRUE(k.resolved) << k.reason;
    n_inside += n.low <= n_true && n_true <= n.high;
    k_inside += k.low <= k_true && k_true <= k.high;
    k_z2 += std::pow((k.value - k_true) / ((k.high - k.low) / 2), 2);
    k_relative2 += std::pow(k.value / k_true - 1, 2);
    EXPECT_LT(std::abs(n.value - n_true), 3 * (n.high - n.low)) << "seed " << seed;
    EXPECT_LT(std::abs(k.value - k_true), 3 * (k.high - k.low)) << "seed " << seed;
    EXPECT_NEAR(n.tau_s, 1.0, 0.3) << "N is read near 1 s";
  }
  EXPECT_GE(n_inside, kRecordings / 2) << n_inside << " of " << kRecordings;
  EXPECT_LE(n_inside, kRecordings * 85 / 100) << n_inside << " of " << kRecordings;
  EXPECT_GE(k_inside, kRecordings / 2) << k_inside << " of " << kRecordings;
  EXPECT_LE(k_inside, kRecordings * 85 / 100) << k_inside << " of " << kRecordings;
  const double k_rms_z = std::sqrt(k_z2 / kRecordings);
  EXPECT_GT(k_rms_z, 0.7);
  EXPECT_LT(k_rms_z, 1.4);
  const double bound = WalkBound(n_true, k_true, 108000 * tau0_s, tau0_s);
  EXPECT_NEAR(bound, 0.068, 0.002);
  EXPECT_LT(std::sqrt(k_relative2 / kRecordings), 1.4 * bound);
}

TEST(AllanTest, ARecordingTooShortForTheRandomWalkSaysSo) {
  const std::vector<double> y = WhiteAndWalk(0.005, 2e-4, 0.01, 6000, 7);  // 60 s
  Result<AllanAnalysis> a = AnalyzeAllan(y, 0.01, "short");
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_TRUE(a->random_walk.resolved);
  EXPECT_FALSE(a->rate_random_walk.resolved);
  EXPECT_NE(a->rate_random_walk.reason.find("too short"), std::string::npos)
      << a->rate_random_walk.reason;
  EXPECT_FALSE(a->bias_instability.resolved) << "white noise alone has no flat part";
  EXPECT_NE(a->bias_instability.reason.find("still falls"), std::string::npos)
      << a->bias_instability.reason;
}

TEST(AllanTest, ReadsTheBiasInstabilityFloor) {
  // White noise plus a random walk has a minimum of σ² = 2nk/√3 at τ = √3·n/k;
  // B is read there as σ_min / 0.664.
  const double n = 0.005, k = 2e-4;
  const std::vector<double> y = WhiteAndWalk(n, k, 0.1, 108000, 3);
  Result<AllanAnalysis> a = AnalyzeAllan(y, 0.1, "floor");
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(a->bias_instability.resolved) << a->bias_instability.reason;
  const double floor = std::sqrt(2 * n * k / std::sqrt(3.0));
  EXPECT_NEAR(a->bias_instability.value * 0.664 / floor, 1.0, 0.25);
  EXPECT_NEAR(std::log(a->bias_instability.tau_s / (std::sqrt(3.0) * n / k)), 0, std::log(3.0));
}

TEST(AllanTest, RefusesWhatItCannotAnalyze) {
  std::vector<double> y(100, 1.0);
  y[41] = std::nan("");
  Result<AllanAnalysis> a = AnalyzeAllan(y, 0.01, "f.txt: Gyr_X");
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().message(),
            "f.txt: Gyr_X: sample 42 is missing: the Allan deviation needs an unbroken series");
  a = AnalyzeAllan(std::vector<double>(10, 1.0), 0.01, "f.txt: Gyr_X");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("10 samples are too few"), std::string::npos);
  a = AnalyzeAllan(std::vector<double>(100, 1.0), 0.01, "f.txt: Gyr_X");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("same value"), std::string::npos);
  a = AnalyzeAllan(WhiteAndWalk(1, 0, 1, 100, 1), 0, "f.txt: Gyr_X");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("sample interval"), std::string::npos);
}

TEST(AllanTest, TakesTheSampleIntervalFromTheHeaderElseTheTimeColumn) {
  Recording r;
  r.source = "r.txt";
  r.update_rate_hz = 400;
  EXPECT_DOUBLE_EQ(*SampleInterval(r), 0.0025);
  r.update_rate_hz.reset();
  r.time_s = {0, 0.01, 0.02, 0.0301, 0.04, 0.05};
  EXPECT_NEAR(*SampleInterval(r), 0.01, 1e-12);
  r.time_s.clear();
  EXPECT_NE(SampleInterval(r).status().message().find("no time column"), std::string::npos);
  r.time_missing = 6;  // a time column the reader dropped
  EXPECT_NE(SampleInterval(r).status().message().find("the time column has 6 missing values"),
            std::string::npos)
      << SampleInterval(r).status().message();
}

}  // namespace
}  // namespace imucal
