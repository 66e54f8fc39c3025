// The seed's Z-score filter: population sigma, one pass, NaN skipped.
#include "core/outliers.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace imucal {
namespace {

TEST(OutliersTest, DropsSamplesBeyondThresholdPopulationSigmas) {
  // Twenty samples: 19 at 0 and one at 10. μ = 0.5, population σ = √(4.75) = 2.179;
  // the spike is (10 − 0.5)/2.179 = 4.36 σ away, the others 0.23 σ.
  std::vector<double> x(19, 0.0);
  x.push_back(10);
  std::vector<std::uint8_t> kept;
  EXPECT_EQ(ZScoreFilter(x, 2.5, &kept), 1u);
  EXPECT_FALSE(kept[19]);
  for (int i = 0; i < 19; ++i) EXPECT_TRUE(kept[i]);
}

TEST(OutliersTest, UsesPopulationNotSampleSigma) {
  // Four samples 0, 0, 0, 1: μ = 0.25, population σ = 0.4330, sample σ = 0.5.
  // The last is 1.732 population σ away but only 1.5 sample σ: a threshold of 1.6
  // separates the two definitions.
  const std::vector<double> x = {0, 0, 0, 1};
  std::vector<std::uint8_t> kept;
  EXPECT_EQ(ZScoreFilter(x, 1.6, &kept), 1u);
  EXPECT_FALSE(kept[3]);
}

TEST(OutliersTest, IsOnePassNotIterated) {
  // After dropping 100, a second pass would drop 10 too (it is then > 2.5 σ of the
  // rest); the seed's filter runs once.
  std::vector<double> x(30, 0.0);
  x.push_back(10);
  x.push_back(100);
  std::vector<std::uint8_t> kept;
  EXPECT_EQ(ZScoreFilter(x, 2.5, &kept), 1u);
  EXPECT_TRUE(kept[30]);
  EXPECT_FALSE(kept[31]);
}

TEST(OutliersTest, SkipsNaNAndKeepsEverythingWhenDisabledOrConstant) {
  const std::vector<double> x = {1, std::nan(""), 1, 50};
  std::vector<std::uint8_t> kept;
  EXPECT_EQ(ZScoreFilter(x, 0, &kept), 0u);
  EXPECT_EQ(kept, (std::vector<std::uint8_t>{1, 0, 1, 1}));
  const std::vector<double> constant(5, 3.0);
  EXPECT_EQ(ZScoreFilter(constant, 2.5, &kept), 0u);
  EXPECT_EQ(kept, std::vector<std::uint8_t>(5, 1));
}

}  // namespace
}  // namespace imucal
