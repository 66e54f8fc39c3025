#include "core/thermal.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "core/simulator.h"
#include "core/units.h"
#include "core/xsens_reader.h"
#include "core/xsens_writer.h"

namespace imucal {
namespace {

// A simulated warm-up as the service receives it: written as an Xsens export and
// read back.
Recording Warmup(const ThermalSimulation& sim, const ImuErrorModel& imu) {
  const std::string text = WriteXsensText(SimulateThermal(imu, sim), {});
  Result<Recording> r = ReadXsensText(text, "warmup.txt", {});
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r.value()) : Recording{};
}

// The truth's coefficients about `reference`: Σ c_j (T − r0)^j − (its value at
// `reference`) = Σ d_k (T − reference)^k, d_k = Σ_{j≥k} c_j C(j, k) (reference − r0)^(j−k).
std::vector<double> Recentred(const std::vector<double>& c, double r0, double reference) {
  std::vector<double> d(c.size(), 0);
  for (std::size_t k = 1; k <= c.size(); ++k) {
    for (std::size_t j = k; j <= c.size(); ++j) {
      double binomial = 1;
      for (std::size_t i = 0; i < k; ++i) binomial = binomial * static_cast<double>(j - i) / static_cast<double>(i + 1);
      d[k - 1] += c[j - 1] * binomial * std::pow(reference - r0, static_cast<double>(j - k));
    }
  }
  return d;
}

struct Case {
  int order;
  Orientation up;
  double latitude_deg;
  std::uint64_t seed;
};

class ThermalTruthTest : public ::testing::TestWithParam<Case> {};

// The fitted change against the truth's over the covered range: within 2 % of the
// truth's largest change there, or 3 of its propagated standard errors (the noise
// floor), whichever is larger; and every coefficient within 5 of its standard
// errors of the truth's. The standard errors include the bias random walk, given
// as an Allan run would give it.
TEST_P(ThermalTruthTest, RecoversTheBiasChangeOfASimulatedWarmup) {
  const Case c = GetParam();
  ThermalSimulation sim;
  sim.seed = c.seed;
  sim.up = c.up;
  sim.latitude_deg = c.latitude_deg;
  sim.truth = RandomThermalTruth(c.order, c.seed);
  ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, c.seed);
  imu.accel_bias_instability = 2e-4;   // about 20 µg
  imu.gyro_bias_instability = 2e-5;    // about 4 deg/h
  ThermalOptions options;
  options.order = c.order;
  options.temperature_lag_s = sim.sensor_lag_s;  // from the datasheet
  options.accel_bias_walk = imu.accel_bias_walk;  // from an Allan run
  options.gyro_bias_walk = imu.gyro_bias_walk;
  Result<ThermalCalibration> fit = FitThermal(Warmup(sim, imu), options);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const ThermalModel* fitted[2] = {&fit->accelerometer, &fit->gyroscope};
  const ThermalModel* truth[2] = {&sim.truth.accel, &sim.truth.gyro};
  for (int s = 0; s < 2; ++s) {
    const ThermalModel& f = *fitted[s];
    const ThermalModel& t = *truth[s];
    const double ref = f.reference_temperature_c;
    for (int a = 0; a < 3; ++a) {
      double largest = 0;
      for (double temp = f.temperature_range_c[0]; temp <= f.temperature_range_c[1]; temp += 0.25) {
        largest = std::max(largest, std::abs(t.Change(temp)[a] - t.Change(ref)[a]));
      }
      for (double temp = f.temperature_range_c[0]; temp <= f.temperature_range_c[1]; temp += 0.25) {
        const double want = t.Change(temp)[a] - t.Change(ref)[a];
        const double floor = 3 * f.ChangeStdError(temp)[a];
        EXPECT_LE(std::abs(f.Change(temp)[a] - want), std::max(0.02 * largest, floor))
            << (s ? "gyro" : "accel") << " axis " << a << " at " << temp << " °C: largest change " << largest;
      }
      const std::vector<double> want = Recentred(t.coefficients[a], t.reference_temperature_c, ref);
      for (int k = 0; k < c.order; ++k) {
        EXPECT_NEAR(f.coefficients[a][k], want[k], 5 * f.coefficient_std_errors[a][k])
            << (s ? "gyro" : "accel") << " axis " << a << " c" << k + 1;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    OrdersSitesAndOrientations, ThermalTruthTest,
    ::testing::Values(Case{1, {2, 1}, 52.239, 1}, Case{2, {0, -1}, 0.0, 2}, Case{3, {1, 1}, -33.9, 3},
                      Case{3, {2, -1}, 64.1, 4}, Case{2, {1, -1}, 35.7, 5}, Case{1, {0, 1}, -12.0, 6}),
    [](const ::testing::TestParamInfo<Case>& info) {  // "Order3_Seed4"
      return "Order" + std::to_string(info.param.order) + "_Seed" + std::to_string(info.param.seed);
    });

// Heating then cooling shows the reading's lag as hysteresis: τ is estimated, and
// the change recovered as well as with τ given.
TEST(ThermalTest, EstimatesTheReadingsLagFromHeatingAndCooling) {
  ThermalSimulation sim;
  sim.seed = 11;
  sim.sensor_lag_s = 60;  // a sensor on the board, away from the die
  sim.truth = RandomThermalTruth(2, 11);
  const ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 11);
  // Up for an hour, then down for an hour: two warm-ups' worth, joined.
  XsensTable up = SimulateThermal(imu, sim);
  std::swap(sim.start_c, sim.end_c);
  sim.seed = 12;
  XsensTable down = SimulateThermal(imu, sim);
  // The second half continues the first: times after it, and the lagged reading
  // starts where the first ended (re-simulated with the start at the end).
  for (std::size_t c = 0; c < up.columns.size(); ++c) {
    std::vector<double>& v = up.columns[c].values;
    const std::vector<double>& w = down.columns[c].values;
    const bool ticks = up.columns[c].name == "SampleTimeFine";
    const double offset = ticks ? v.back() + 100 - w.front() : 0;
    for (double x : w) v.push_back(x + offset);
  }
  Result<Recording> r = ReadXsensText(WriteXsensText(up, {}), "updown.txt", {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  ThermalOptions options;
  options.order = 2;
  Result<ThermalCalibration> fit = FitThermal(*r, options);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->lag_source, "estimated from heating and cooling");
  EXPECT_NEAR(fit->temperature_lag_s, 60, 15);
}

// A monotonic warm-up cannot show the lag: none is applied unless given, and the
// heating rate says how much one would matter.
TEST(ThermalTest, AppliesNoLagToAWarmupUnlessGiven) {
  ThermalSimulation sim;
  sim.seconds = 1800;
  sim.truth = RandomThermalTruth(1, 3);
  const Recording r = Warmup(sim, RandomErrorModel(ImuGrade::kMems, 3));
  Result<ThermalCalibration> fit = FitThermal(r, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->lag_source, "none");
  EXPECT_EQ(fit->temperature_lag_s, 0);
  // 45 °C over θ = 900 s: 3 °C/min at the start (less after the smoothing).
  EXPECT_NEAR(fit->max_rate_c_per_min, 3.0, 0.2);
  ThermalOptions given;
  given.temperature_lag_s = 5;
  Result<ThermalCalibration> with = FitThermal(r, given);
  ASSERT_TRUE(with.ok());
  EXPECT_EQ(with->lag_source, "given");
  EXPECT_EQ(with->temperature_lag_s, 5);
}

// Order `auto` picks the truth's order by BIC on a low-noise IMU.
TEST(ThermalTest, ChoosesTheOrderByBic) {
  ThermalSimulation sim;
  sim.truth = RandomThermalTruth(2, 7);
  ImuErrorModel imu = RandomErrorModel(ImuGrade::kTactical, 7);
  ThermalOptions options;
  options.order = std::nullopt;
  Result<ThermalCalibration> fit = FitThermal(Warmup(sim, imu), options);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->order_criterion, "bic");
  EXPECT_EQ(fit->accelerometer.order, 2);
  EXPECT_EQ(fit->gyroscope.order, 2);
}

// What a thermal run must be, each refusal naming the file and the reason.
TEST(ThermalTest, RefusesWhatIsNotAStillRecordingOverTenDegrees) {
  ThermalSimulation sim;
  sim.seconds = 900;
  sim.truth = RandomThermalTruth(1, 5);
  const ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 5);
  const Recording good = Warmup(sim, imu);
  ASSERT_TRUE(FitThermal(good, {}).ok());
  struct Bad {
    const char* what;
    std::function<void(Recording&)> spoil;
    const char* expected;
  };
  const Bad cases[] = {
      {"no temperature", [](Recording& r) { r.temperature_c.clear(); }, "warmup.txt: no temperature column"},
      {"no time", [](Recording& r) { r.time_s.clear(); r.update_rate_hz.reset(); },
       "warmup.txt: no time column"},
      {"constant", [](Recording& r) { std::fill(r.temperature_c.begin(), r.temperature_c.end(), 21.5); },
       "warmup.txt: the temperature is constant at 21.5 °C"},
      {"8 °C", [](Recording& r) { for (double& t : r.temperature_c) t = 20 + (t + 10) * 8 / 45; },
       "warmup.txt: the temperature covers only"},
      {"implausible", [](Recording& r) { r.temperature_c[5000] = 150; },
       "warmup.txt: sample 5001 (t = 50.0 s): temperature 150 °C is not plausible"},
      {"turned over", [](Recording& r) { for (std::size_t i = 40000; i < r.size(); ++i) r.channels[2][i] *= -1; },
       "warmup.txt: the IMU moved at t = 400 s (the gravity direction turned"},
      {"rotated", [](Recording& r) { for (std::size_t i = 30000; i < 30100; ++i) r.channels[5][i] += 0.5; },
       "warmup.txt: the IMU moved at t = 300 s (a rate of"},
  };
  for (const Bad& c : cases) {
    Recording r = good;
    c.spoil(r);
    Result<ThermalCalibration> fit = FitThermal(r, {});
    ASSERT_FALSE(fit.ok()) << c.what;
    EXPECT_NE(fit.status().message().find(c.expected), std::string::npos) << c.what << ": " << fit.status().message();
  }
  ThermalOptions order;
  order.order = 6;
  EXPECT_NE(FitThermal(good, order).status().message().find(
                "field order: 6 is not one of 1, 2, 3, 4, 5, auto"),
            std::string::npos);
  // A bin width of zero would divide by zero in the binning: refused in core.
  ThermalOptions zero_bins;
  zero_bins.bin_width_c = 0;
  EXPECT_EQ(FitThermal(good, zero_bins).status().message(),
            "field bin_width_c: 0 is outside 0.05 to 5");
}

}  // namespace
}  // namespace imucal
