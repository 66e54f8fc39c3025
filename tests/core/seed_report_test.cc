// Seed mode against the seed report's Appendix B. The report prints each run's
// biases and scale factors, not its pose means, so the means are rebuilt here by
// inverting the report's formulas with the report's constants (g = 9.80665, the
// Earth term 15.04/3600 sin 52.239°). What this checks, then: that seed mode pairs
// the poses as the report does (sensitive axis up and down, signs), uses exactly
// those constants (standard mode, with its own, misses the printed digits), and
// that its run-to-run differences are the report's printed tables, which were
// computed apart from the runs printed here. That seed mode computes the report's
// numbers from raw files is tests/cli/seed_script_test.cc's (a pandas port of the
// report's script, on the same simulated files, to 1e-12).
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/run_to_run.h"
#include "core/six_position.h"

namespace imucal {
namespace {

// A number as the report prints it, with the tolerance its printed digits imply.
struct Printed {
  const char* text;
  double value() const { return std::stod(text); }
  double half_ulp() const {
    const std::string s = text;
    const std::size_t dot = s.find('.');
    const int decimals = dot == std::string::npos ? 0 : static_cast<int>(s.size() - dot - 1);
    return 0.5 * std::pow(10.0, -decimals);
  }
};

struct ReportRun {
  Printed accel_bias[3], accel_scale[3], gyro_bias[3], gyro_scale[3];
};

// Appendix B, runs 1-5 (x, y, z).
const ReportRun kRuns[5] = {
    {{{"0.005546"}, {"0.009344"}, {"-0.012661"}}, {{"0.000472"}, {"-0.000427"}, {"0.000504"}},
     {{"-0.003669"}, {"0.000563"}, {"-0.001267"}}, {{"-0.989353"}, {"-0.989081"}, {"-0.989407"}}},
    {{{"0.007536"}, {"0.009307"}, {"-0.012125"}}, {{"0.000413"}, {"-0.000412"}, {"0.000415"}},
     {{"-0.003720"}, {"0.000572"}, {"-0.001235"}}, {{"-0.971483"}, {"-0.995438"}, {"-1.003476"}}},
    {{{"0.002186"}, {"0.010954"}, {"-0.012225"}}, {{"0.000466"}, {"-0.000398"}, {"0.000444"}},
     {{"-0.003768"}, {"0.000648"}, {"-0.001457"}}, {{"-1.000354"}, {"-0.990428"}, {"-0.982728"}}},
    {{{"0.003551"}, {"0.008711"}, {"-0.009682"}}, {{"0.000397"}, {"-0.000462"}, {"0.000418"}},
     {{"-0.003694"}, {"0.000530"}, {"-0.001489"}}, {{"-1.00879"}, {"-1.00375"}, {"-0.98219"}}},
    {{{"0.002724"}, {"0.009674"}, {"-0.012367"}}, {{"0.000459"}, {"-0.000459"}, {"0.000388"}},
     {{"-0.003702"}, {"0.000610"}, {"-0.001496"}}, {{"-0.984771"}, {"-1.003194"}, {"-0.992422"}}},
};

// The run-to-run tables of Appendix B: bias and scale rows, x y z.
struct ReportTable {
  int from_run;  // 1-based; the table is run from_run+1 minus run from_run
  Printed accel_bias[3], accel_scale[3], gyro_bias[3], gyro_scale[3];
};
const ReportTable kTables[2] = {
    {2,
     {{"-0.005349"}, {"0.001647"}, {"-0.0001"}},
     {{"0.000053"}, {"0.000014"}, {"0.000028"}},
     {{"-0.000048"}, {"0.000076"}, {"-0.000222"}},
     {{"-0.02887"}, {"0.00501"}, {"0.020748"}}},
    {3,
     {{"0.001364"}, {"-0.002243"}, {"0.002543"}},
     {{"-0.000069"}, {"-0.000064"}, {"-0.000026"}},
     {{"0.000074"}, {"-0.000118"}, {"-0.000032"}},
     {{"-0.008436"}, {"-0.013322"}, {"0.000538"}}},
};

// Inverts the seed's formulas: with b = (up + down)/2 and S = (up − down − 2r)/(2r),
// up = b + r (1 + S) and down = b − r (1 + S). Non-sensitive axes read their bias.
std::vector<PositionSummary> PoseMeans(const ReportRun& run) {
  const double g = 9.80665;  // scipy.constants.g
  const double earth = 15.04 / 3600 * std::sin(52.239 * 3.14159265358979323846 / 180);
  std::vector<PositionSummary> poses;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {1, -1}) {
      PositionSummary p;
      p.file = std::string(1, sign > 0 ? '+' : '-') + char('x' + axis);
      for (int k = 0; k < 3; ++k) {
        p.channels[k].mean = run.accel_bias[k].value();
        p.channels[3 + k].mean = run.gyro_bias[k].value();
      }
      p.channels[axis].mean += sign * g * (1 + run.accel_scale[axis].value());
      p.channels[3 + axis].mean += sign * earth * (1 + run.gyro_scale[axis].value());
      poses.push_back(p);
    }
  }
  return poses;
}

TEST(SeedReportTest, SeedModeInvertsTheReportsFormulasWithItsConstantsForEveryRun) {
  SixPositionOptions options;
  options.mode = Mode::kSeed;
  for (int r = 0; r < 5; ++r) {
    SCOPED_TRACE("run " + std::to_string(r + 1));
    Result<SixPositionCalibration> cal = CalibrateSixPosition(PoseMeans(kRuns[r]), options);
    ASSERT_TRUE(cal.ok()) << cal.status().message();
    ASSERT_TRUE(cal->gyroscope.scale_factor.has_value());
    for (int k = 0; k < 3; ++k) {
      const ReportRun& p = kRuns[r];
      EXPECT_NEAR(cal->accelerometer.bias[k], p.accel_bias[k].value(), p.accel_bias[k].half_ulp());
      EXPECT_NEAR(cal->accelerometer.scale_factor[k], p.accel_scale[k].value(),
                  p.accel_scale[k].half_ulp());
      EXPECT_NEAR(cal->gyroscope.bias[k], p.gyro_bias[k].value(), p.gyro_bias[k].half_ulp());
      EXPECT_NEAR((*cal->gyroscope.scale_factor)[k], p.gyro_scale[k].value(),
                  p.gyro_scale[k].half_ulp());
    }
  }
}

TEST(SeedReportTest, StandardModeOnTheSameMeansDoesNotReproduceTheSeedNumbers) {
  // Local gravity and SI Earth rate change the scale factors: the seed constants
  // really are what makes the test above pass.
  Result<SixPositionCalibration> cal = CalibrateSixPosition(PoseMeans(kRuns[1]), {});
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  EXPECT_GT(std::abs(cal->accelerometer.two_position.scale_factor[0] - 0.000413), 1e-4);
  EXPECT_FALSE(cal->gyroscope.scale_factor.has_value());
}

TEST(SeedReportTest, RunToRunDifferencesAreTheReportsTablesBetweenRuns2To3And3To4) {
  SixPositionOptions options;
  options.mode = Mode::kSeed;
  std::vector<RunParameters> runs;
  for (int r = 0; r < 5; ++r) {
    Result<SixPositionCalibration> cal = CalibrateSixPosition(PoseMeans(kRuns[r]), options);
    ASSERT_TRUE(cal.ok()) << cal.status().message();
    runs.push_back({"run " + std::to_string(r + 1), std::nullopt, cal->accelerometer.bias,
                    cal->accelerometer.scale_factor, cal->gyroscope.bias,
                    cal->gyroscope.scale_factor, std::nullopt});
  }
  Result<RunToRun> drift = ComputeRunToRun(runs, {});
  ASSERT_TRUE(drift.ok()) << drift.status().message();
  ASSERT_EQ(drift->differences.size(), 4u);
  for (const ReportTable& t : kTables) {
    SCOPED_TRACE("between run " + std::to_string(t.from_run) + " and " +
                 std::to_string(t.from_run + 1));
    const RunDifference& d = drift->differences[t.from_run - 1];
    EXPECT_EQ(d.from_run, "run " + std::to_string(t.from_run));
    ASSERT_TRUE(d.gyro_scale_factor.has_value());
    // The report subtracted unrounded values; ours are rounded to 6 decimals, so a
    // difference may be off by up to 1e-6 beyond the printed precision.
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(d.accel_bias[k], t.accel_bias[k].value(), t.accel_bias[k].half_ulp() + 1e-6);
      EXPECT_NEAR(d.accel_scale_factor[k], t.accel_scale[k].value(),
                  t.accel_scale[k].half_ulp() + 1e-6);
      EXPECT_NEAR(d.gyro_bias[k], t.gyro_bias[k].value(), t.gyro_bias[k].half_ulp() + 1e-6);
      EXPECT_NEAR((*d.gyro_scale_factor)[k], t.gyro_scale[k].value(),
                  t.gyro_scale[k].half_ulp() + 1e-6);
    }
  }
}

}  // namespace
}  // namespace imucal
