// Lines of run parameters against temperature, and the spread a thermal model removes.
#include "core/temperature_trend.h"

#include <random>

#include <gtest/gtest.h>

namespace imucal {
namespace {

// Runs whose biases follow b0 + s (T − 20) + Δb_model(T), with noise σ per run.
std::vector<RunParameters> Runs(const std::vector<double>& temperatures, const Eigen::Vector3d& slope,
                                const ThermalModel* model, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  std::vector<RunParameters> runs;
  for (double t : temperatures) {
    RunParameters r;
    r.run_id = std::to_string(runs.size() + 1);
    r.temperature_c = t;
    const Eigen::Vector3d thermal = model ? model->Change(t) : Eigen::Vector3d::Zero();
    r.accel_bias = Eigen::Vector3d(0.1, -0.2, 0.05) + slope * (t - 20) + thermal +
                   Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    r.accel_scale_factor = Eigen::Vector3d(1e-3, 2e-3, -1e-3) + 1e-5 * (t - 20) * Eigen::Vector3d::Ones();
    r.gyro_bias = 0.01 * r.accel_bias;
    runs.push_back(r);
  }
  return runs;
}

TEST(TemperatureTrendTest, RecoversTheSlopesAcrossRunsWithinTheirStandardErrors) {
  const Eigen::Vector3d slope(2e-3, -1e-3, 5e-4);  // m/s² per °C
  const std::vector<RunParameters> runs = Runs({5, 12, 20, 27, 35, 41}, slope, nullptr, 1e-3, 1);
  Result<TemperatureTrend> trend = FitTemperatureTrend(runs);
  ASSERT_TRUE(trend.ok()) << trend.status().message();
  EXPECT_EQ(trend->runs, 6u);
  EXPECT_DOUBLE_EQ(trend->temperature_range_c[0], 5);
  EXPECT_DOUBLE_EQ(trend->temperature_range_c[1], 41);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(trend->accel_bias.slope_per_c[a], slope[a], 4 * trend->accel_bias.slope_std_error[a]) << a;
    EXPECT_GT(trend->accel_bias.slope_std_error[a], 0);
    EXPECT_NEAR(trend->accel_scale_factor.slope_per_c[a], 1e-5, 1e-12);
    EXPECT_NEAR(trend->gyro_bias.slope_per_c[a], 0.01 * trend->accel_bias.slope_per_c[a], 1e-12);
    EXPECT_GT(trend->accel_bias.explained_fraction[a], 0.9) << a;  // the slope dominates the noise
  }
}

TEST(TemperatureTrendTest, NeedsThreeTemperaturesOneDegreeApart) {
  const std::vector<RunParameters> runs = Runs({20, 20.4, 20.8, 30}, Eigen::Vector3d::Zero(), nullptr, 1e-3, 2);
  Result<TemperatureTrend> trend = FitTemperatureTrend(runs);
  ASSERT_FALSE(trend.ok());
  EXPECT_NE(trend.status().message().find("at 2 temperature(s) 1 °C or more apart"), std::string::npos)
      << trend.status().message();
}

TEST(TemperatureTrendTest, AThermalModelExplainsTheSpreadItCaused) {
  ThermalModel model;
  model.order = 2;
  model.reference_temperature_c = 25;
  model.temperature_range_c = {-10, 50};
  for (int a = 0; a < 3; ++a) model.coefficients[a] = {1e-3 * (a + 1), -2e-5};
  const std::vector<RunParameters> runs = Runs({0, 10, 22, 31, 45}, Eigen::Vector3d::Zero(), &model, 2e-4, 3);
  Result<ExplainedSpread> spread = ExplainSpread(runs, model, model);
  ASSERT_TRUE(spread.ok()) << spread.status().message();
  EXPECT_EQ(spread->runs, 5u);
  for (int a = 0; a < 3; ++a) {
    EXPECT_GT(spread->accel_bias_fraction[a], 0.95) << a;
    EXPECT_LT(spread->accel_bias_std_after[a], 5e-4) << a;  // the noise left
  }
  // A model of the wrong sign doubles the change: it adds spread.
  ThermalModel wrong = model;
  for (auto& c : wrong.coefficients) c = {-c[0], -c[1]};
  Result<ExplainedSpread> worse = ExplainSpread(runs, wrong, wrong);
  ASSERT_TRUE(worse.ok());
  EXPECT_LT(worse->accel_bias_fraction[0], -1);
}

}  // namespace
}  // namespace imucal
