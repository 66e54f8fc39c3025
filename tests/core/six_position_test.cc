// Six-position calibration: round trips on simulated runs with known errors, and
// inputs that must be refused.
#include "core/six_position.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>

#include <gtest/gtest.h>

#include "core/earth.h"
#include "core/simulator.h"
#include "core/xsens_reader.h"
#include "core/xsens_writer.h"
#include "tests/eigen_matchers.h"

namespace imucal {
namespace {

using imucal::testing::IsNear;

struct SimulatedRun {
  ImuErrorModel imu;
  SixPositionSimulation sim;
  std::vector<PositionSummary> poses;  // shuffled, read back from Xsens text
};

// Simulates, writes each pose as Xsens text, reads and summarizes it, and shuffles
// the poses so that nothing but the data tells their orientation. Call it under
// ASSERT_NO_FATAL_FAILURE.
void Simulate(const ImuErrorModel& imu, SixPositionSimulation sim, XsensFormat format,
              SimulatedRun* run) {
  *run = SimulatedRun{imu, sim, {}};
  const std::vector<SimulatedPose> poses = SimulateSixPosition(imu, sim);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const std::string name = "MT_" + std::to_string(sim.seed) + "_" + std::to_string(i) + ".txt";
    Result<Recording> rec = ReadXsensText(WriteXsensText(poses[i].table, format), name, {});
    ASSERT_TRUE(rec.ok()) << rec.status().message();
    Result<PositionSummary> summary = SummarizePosition(*rec, {});
    ASSERT_TRUE(summary.ok()) << summary.status().message();
    run->poses.push_back(*summary);
  }
  std::shuffle(run->poses.begin(), run->poses.end(), std::mt19937_64(sim.seed + 99));
}

void SimulateGrade(ImuGrade grade, std::uint64_t seed, SimulatedRun* run, XsensFormat format = {}) {
  SixPositionSimulation sim;
  sim.seed = seed;
  Simulate(RandomErrorModel(grade, seed), sim, format, run);
}

// Standard deviation of one pose's channel mean: white noise σ/√n, plus the mean
// of a bias random walk over the pose, q √(T/3).
double PoseMeanSd(double noise_density, double bias_walk, const SixPositionSimulation& sim) {
  const double sigma = noise_density * std::sqrt(sim.rate_hz);
  const double n = sim.seconds * sim.rate_hz;
  return std::sqrt(sigma * sigma / n + bias_walk * bias_walk * sim.seconds / 3);
}

Eigen::Matrix3d OffDiagonal(Eigen::Matrix3d m) {
  m.diagonal().setZero();
  return m;
}

Result<SixPositionCalibration> Calibrate(const SimulatedRun& run, SixPositionOptions options = {}) {
  options.latitude_deg = run.sim.latitude_deg;
  options.height_m = run.sim.height_m;
  return CalibrateSixPosition(run.poses, options);
}

TEST(SixPositionTest, RecoversBiasScaleAndMisalignmentFromSimulatedMemsRuns) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const XsensFormat format{seed % 2 ? '\t' : ' ', seed <= 2};
    SimulatedRun run;
    ASSERT_NO_FATAL_FAILURE(SimulateGrade(ImuGrade::kMems, seed, &run, format));
    Result<SixPositionCalibration> cal = Calibrate(run);
    ASSERT_TRUE(cal.ok()) << cal.status().message();
    const double g = NormalGravity(run.sim.latitude_deg, 0);
    EXPECT_NEAR(cal->gravity_m_s2, g, 1e-12);

    const double acc_sd = PoseMeanSd(run.imu.accel_noise_density, run.imu.accel_bias_walk, run.sim);
    const AccelCalibration& a = cal->accelerometer;
    EXPECT_EQ(a.method, AccelMethod::kLeastSquares);
    // b is the mean over six poses; column k of M is (u(+k) − u(−k)) / 2g.
    EXPECT_TRUE(IsNear(a.bias, run.imu.accel_bias_m_s2, 5 * acc_sd / std::sqrt(6.0)));
    EXPECT_TRUE(IsNear(a.scale_factor, run.imu.accel_m.diagonal(),
                       5 * std::sqrt(2.0) * acc_sd / (2 * g)));
    EXPECT_TRUE(IsNear(a.misalignment, OffDiagonal(run.imu.accel_m),
                       5 * std::sqrt(2.0) * acc_sd / (2 * g)));
    // The seed's two-position formulas see the same truth, less precisely for b.
    EXPECT_TRUE(IsNear(a.two_position.bias, run.imu.accel_bias_m_s2, 5 * acc_sd));
    EXPECT_TRUE(IsNear(a.two_position.scale_factor, run.imu.accel_m.diagonal(),
                       5 * std::sqrt(2.0) * acc_sd / (2 * g)));

    const double gyro_sd = PoseMeanSd(run.imu.gyro_noise_density, run.imu.gyro_bias_walk, run.sim);
    // Horizontal Earth rate leaks into the axis through cross-axis terms.
    const double leak = 2 * OffDiagonal(run.imu.gyro_m).cwiseAbs().maxCoeff() * kEarthRate_rad_s;
    const GyroCalibration& w = cal->gyroscope;
    EXPECT_TRUE(IsNear(w.bias, run.imu.gyro_bias_rad_s, 5 * gyro_sd / std::sqrt(2.0) + leak));
    EXPECT_FALSE(w.scale_factor_observable);
    EXPECT_FALSE(w.scale_factor.has_value());
    EXPECT_NE(w.scale_factor_note.find("not observable"), std::string::npos);
    EXPECT_NE(w.scale_factor_note.find("rate table"), std::string::npos);
    EXPECT_TRUE(w.correction.matrix.isIdentity());

    for (int p = 0; p < 6; ++p) {
      EXPECT_EQ(cal->positions[p].orientation.index(), p);
      // File i of the simulation holds pose i.
      EXPECT_EQ(cal->positions[p].summary.file,
                "MT_" + std::to_string(seed) + "_" + std::to_string(p) + ".txt");
    }
  }
}

TEST(SixPositionTest, ReportedStdErrorsMatchTheSimulatedNoise) {
  SimulatedRun run;
  ASSERT_NO_FATAL_FAILURE(SimulateGrade(ImuGrade::kMems, 11, &run));
  Result<SixPositionCalibration> cal = Calibrate(run);
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  const double acc_sd = PoseMeanSd(run.imu.accel_noise_density, run.imu.accel_bias_walk, run.sim);
  ASSERT_TRUE(cal->accelerometer.bias_std_error.has_value());
  for (int k = 0; k < 3; ++k) {
    // Batch means carry ±16 % (1σ) of their own; the filter trims about 7 % of σ.
    EXPECT_GT((*cal->accelerometer.bias_std_error)[k], 0.5 * acc_sd / std::sqrt(6.0));
    EXPECT_LT((*cal->accelerometer.bias_std_error)[k], 1.5 * acc_sd / std::sqrt(6.0));
  }
}

TEST(SixPositionTest, CorrectionMapsEveryPoseToGravityAlongItsAxis) {
  SimulatedRun run;
  ASSERT_NO_FATAL_FAILURE(SimulateGrade(ImuGrade::kMems, 5, &run));
  Result<SixPositionCalibration> cal = Calibrate(run);
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  const double acc_sd = PoseMeanSd(run.imu.accel_noise_density, run.imu.accel_bias_walk, run.sim);
  for (const CalibratedPosition& p : cal->positions) {
    Eigen::Vector3d expected = Eigen::Vector3d::Zero();
    expected[p.orientation.axis] = p.orientation.sign * cal->gravity_m_s2;
    EXPECT_TRUE(IsNear(Apply(cal->accelerometer.correction, p.summary.accel_mean()), expected,
                       5 * acc_sd))
        << Name(p.orientation);
    // The fit leaves residuals of the order of the pose means' noise.
    EXPECT_LT(p.accel_residual_m_s2->norm(), 5 * acc_sd);
  }
}

TEST(SixPositionTest, RecoversTacticalGyroScaleFactorFromEarthRate) {
  ImuErrorModel imu = RandomErrorModel(ImuGrade::kTactical, 21);
  // A large trim error so the estimate is tested well above its noise: with 600 s
  // per pose the scale factor's standard error is about 0.8 %.
  imu.gyro_m.diagonal() << 0.05, -0.04, 0.06;
  SixPositionSimulation sim;
  sim.seed = 21;
  sim.seconds = 600;
  SimulatedRun run;
  ASSERT_NO_FATAL_FAILURE(Simulate(imu, sim, {}, &run));
  Result<SixPositionCalibration> cal = Calibrate(run);
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  const GyroCalibration& w = cal->gyroscope;
  ASSERT_TRUE(w.scale_factor_observable) << w.scale_factor_note;
  ASSERT_TRUE(w.scale_factor.has_value());
  const double omega_up = kEarthRate_rad_s * std::sin(sim.latitude_deg * 3.14159265358979 / 180);
  const double diff_sd = std::sqrt(2.0) * PoseMeanSd(imu.gyro_noise_density, imu.gyro_bias_walk, sim);
  const double leak = 2 * OffDiagonal(imu.gyro_m).cwiseAbs().maxCoeff() * kEarthRate_rad_s;
  const double scale_sd = (diff_sd + leak) / (2 * omega_up);
  EXPECT_TRUE(IsNear(*w.scale_factor, imu.gyro_m.diagonal(), 5 * scale_sd));
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT((*w.scale_factor_std_error)[k], 0.5 * diff_sd / (2 * omega_up));
    EXPECT_LT((*w.scale_factor_std_error)[k], 1.5 * diff_sd / (2 * omega_up));
  }
  EXPECT_TRUE(IsNear(w.correction.matrix.diagonal(),
                     (Eigen::Vector3d::Ones() + *w.scale_factor).cwiseInverse(), 1e-12));
}

TEST(SixPositionTest, LocalGravityRemovesTheScaleErrorThatStandardGravityAdds) {
  // At the equator g = 9.7803 m/s², 0.27 % below standard g. Seed mode (standard g)
  // puts that into every scale factor; standard mode does not.
  SixPositionSimulation sim;
  sim.seed = 8;
  sim.latitude_deg = 0;
  SimulatedRun run;
  ASSERT_NO_FATAL_FAILURE(Simulate(RandomErrorModel(ImuGrade::kMems, 8), sim, {}, &run));
  SixPositionOptions seed;
  seed.mode = Mode::kSeed;
  Result<SixPositionCalibration> standard_cal = Calibrate(run);
  Result<SixPositionCalibration> seed_cal = Calibrate(run, seed);
  ASSERT_TRUE(standard_cal.ok() && seed_cal.ok());
  const double g = NormalGravity(0, 0);
  const double acc_sd = PoseMeanSd(run.imu.accel_noise_density, run.imu.accel_bias_walk, sim);
  const double tol = 5 * std::sqrt(2.0) * acc_sd / (2 * g);
  const Eigen::Vector3d truth = run.imu.accel_m.diagonal();
  EXPECT_TRUE(IsNear(standard_cal->accelerometer.scale_factor, truth, tol));
  // (1 + S_true) g / 9.80665 − 1
  const Eigen::Vector3d seed_expected =
      ((Eigen::Vector3d::Ones() + truth) * g / 9.80665).array() - 1;
  EXPECT_TRUE(IsNear(seed_cal->accelerometer.scale_factor, seed_expected, tol));
  EXPECT_EQ(seed_cal->gravity_source, GravitySource::kSeed);
  EXPECT_EQ(seed_cal->accelerometer.method, AccelMethod::kTwoPosition);
  EXPECT_TRUE(seed_cal->accelerometer.misalignment.isZero());
}

TEST(SixPositionTest, GivenGravityReplacesNormalGravity) {
  SixPositionSimulation sim;
  sim.seed = 9;
  sim.gravity_m_s2 = 9.8123;
  SimulatedRun run;
  ASSERT_NO_FATAL_FAILURE(Simulate(RandomErrorModel(ImuGrade::kMems, 9), sim, {}, &run));
  SixPositionOptions options;
  options.gravity_m_s2 = 9.8123;
  Result<SixPositionCalibration> cal = Calibrate(run, options);
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  EXPECT_EQ(cal->gravity_source, GravitySource::kGiven);
  const double acc_sd = PoseMeanSd(run.imu.accel_noise_density, run.imu.accel_bias_walk, sim);
  EXPECT_TRUE(IsNear(cal->accelerometer.scale_factor, run.imu.accel_m.diagonal(),
                     5 * std::sqrt(2.0) * acc_sd / (2 * 9.8123)));
}

// Poses of a clean run, for the refusal cases below to spoil one at a time.
const SimulatedRun& CleanRun() {
  static const SimulatedRun run = [] {
    SimulatedRun r;
    SimulateGrade(ImuGrade::kMems, 31, &r);
    return r;
  }();
  return run;
}

void ExpectRefused(std::vector<PositionSummary> poses, const SixPositionOptions& options,
                   const std::string& expected) {
  Result<SixPositionCalibration> cal = CalibrateSixPosition(std::move(poses), options);
  ASSERT_FALSE(cal.ok()) << "expected: " << expected;
  EXPECT_EQ(cal.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(cal.status().message().find(expected), std::string::npos)
      << "message: " << cal.status().message();
}

int IndexOf(const std::vector<PositionSummary>& poses, int axis, int sign) {
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector3d f = poses[i].accel_mean();
    if (std::abs(f[axis]) > 9 && f[axis] * sign > 0) return static_cast<int>(i);
  }
  return -1;
}

// One pose's samples in an export layout MT Manager (or a lab's script) writes.
// Every layout prints the same numbers, so each must calibrate exactly alike.
enum class Layout { kLongTab, kShortSpace, kMtw2Tab, kMtw2Space, kWideEmptyFieldsCrlf, kCsv };

std::string InLayout(const Recording& r, Layout layout) {
  const bool mtw2 = layout == Layout::kMtw2Tab || layout == Layout::kMtw2Space;
  const char* d = layout == Layout::kCsv ? "," : (layout == Layout::kShortSpace || layout == Layout::kMtw2Space) ? " " : "\t";
  const char* eol = layout == Layout::kWideEmptyFieldsCrlf ? "\r\n" : "\n";
  std::string out;
  if (layout == Layout::kLongTab || layout == Layout::kWideEmptyFieldsCrlf) {
    out = std::string("// General information:") + eol + "//  MT Manager version: 2022.0.0" + eol +
          "// Device information:" + eol + "//  DeviceId: " + r.device_id + eol +
          "//  ProductCode: MTi-630-8A1G6" + eol + "// Device settings:" + eol +
          "//  Update Rate: 100.0Hz" + eol + "// Device settings end" + eol;
  } else if (mtw2) {
    out = "// Start Time: Unknown  \n// Update Rate: 100.0Hz  \n// Filter Profile: human (46.1)  \n"
          "// Option Flags: AHS Disabled, ICC Disabled  \n// Firmware Version: 4.0.2  \n";
  } else if (layout == Layout::kShortSpace) {
    out = "// Start Time: Unknown\n// Update Rate: 100.0Hz\n";
  }
  std::vector<std::string> before, after;  // columns around the six channels
  if (mtw2) {
    before = {"PacketCounter", "SampleTimeFine", "Year", "Month", "Day", "Second"};
    after = {"Roll", "Pitch", "Yaw"};
  } else if (layout == Layout::kWideEmptyFieldsCrlf) {
    before = {"PacketCounter", "SampleTimeFine", "UTC_Nano", "UTC_Year", "UTC_Month", "UTC_Day", "FreeAcc_X",
              "FreeAcc_Y", "FreeAcc_Z"};
    after = {"Mag_X", "Mag_Y", "Mag_Z", "Status"};
  } else if (layout != Layout::kCsv) {
    before = {"PacketCounter"};
  }
  std::string names;
  for (const std::string& c : before) names += c + d;
  for (int c = 0; c < kChannelCount; ++c) names += std::string(kChannelNames[c]) + (c < 5 ? d : "");
  for (const std::string& c : after) names += d + c;
  out += names + eol;
  char number[32];
  for (std::size_t i = 0; i < r.size(); ++i) {
    std::string row;
    for (std::size_t k = 0; k < before.size(); ++k) {
      // MTw2: NaN time and date; the wide layout: empty UTC and free acceleration.
      row += (k == 0 ? std::to_string(i) : mtw2 ? "NaN" : k == 1 ? std::to_string(1000 + 100 * i) : "") + d;
    }
    for (int c = 0; c < kChannelCount; ++c) {
      std::snprintf(number, sizeof number, "%.9g", r.channels[c][i]);
      row += number + std::string(c < 5 ? d : "");
    }
    for (std::size_t k = 0; k < after.size(); ++k) row += std::string(d) + (mtw2 && k == 2 ? "NaN" : "0.5");
    out += row + eol;
  }
  return out;
}

TEST(SixPositionTest, EveryExportLayoutCalibratesAlike) {
  const ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 21);
  SixPositionSimulation sim;
  sim.seed = 21;
  sim.seconds = 20;
  std::vector<Recording> originals;
  for (const SimulatedPose& pose : SimulateSixPosition(imu, sim)) {
    Result<Recording> r = ReadXsensText(WriteXsensText(pose.table, {}), "sim.txt", {});
    ASSERT_TRUE(r.ok()) << r.status().message();
    originals.push_back(std::move(r.value()));
  }
  std::optional<SixPositionCalibration> reference;
  for (Layout layout : {Layout::kLongTab, Layout::kShortSpace, Layout::kMtw2Tab, Layout::kMtw2Space,
                        Layout::kWideEmptyFieldsCrlf, Layout::kCsv}) {
    SCOPED_TRACE(static_cast<int>(layout));
    std::vector<PositionSummary> poses;
    for (const Recording& original : originals) {
      Result<Recording> r = ReadXsensText(InLayout(original, layout), "pose.txt", {});
      ASSERT_TRUE(r.ok()) << r.status().message();
      EXPECT_EQ(r->size(), original.size());
      Result<PositionSummary> p = SummarizePosition(*r, {});
      ASSERT_TRUE(p.ok()) << p.status().message();
      poses.push_back(*p);
    }
    SixPositionOptions options;
    options.latitude_deg = sim.latitude_deg;
    Result<SixPositionCalibration> cal = CalibrateSixPosition(poses, options);
    ASSERT_TRUE(cal.ok()) << cal.status().message();
    if (!reference) {
      reference = *cal;
      continue;
    }
    EXPECT_TRUE(IsNear(cal->accelerometer.bias, reference->accelerometer.bias, 1e-12));
    EXPECT_TRUE(IsNear(cal->accelerometer.scale_factor, reference->accelerometer.scale_factor, 1e-12));
    EXPECT_TRUE(IsNear(cal->gyroscope.bias, reference->gyroscope.bias, 1e-12));
  }
}

TEST(SixPositionTest, RefusesFiveRecordings) {
  std::vector<PositionSummary> poses = CleanRun().poses;
  poses.pop_back();
  ExpectRefused(poses, {}, "a six-position test needs six recordings, one per axis up and one "
                           "per axis down; got 5");
}

TEST(SixPositionTest, RefusesARepeatedPoseAndNamesTheMissingOne) {
  std::vector<PositionSummary> poses = CleanRun().poses;
  const int plus_z = IndexOf(poses, 2, 1), minus_z = IndexOf(poses, 2, -1);
  poses[minus_z] = poses[plus_z];
  poses[minus_z].file = "copy.txt";
  ExpectRefused(poses, {}, "+z is up in both '");
  ExpectRefused(poses, {}, "'; missing: -z");
}

TEST(SixPositionTest, RefusesALabelTheDataContradicts) {
  std::vector<PositionSummary> poses = CleanRun().poses;
  const int plus_x = IndexOf(poses, 0, 1);
  poses[plus_x].label = Orientation{1, -1};
  ExpectRefused(poses, {}, "labelled -y but the data shows +x up");
}

TEST(SixPositionTest, RefusesAccelerometerInGDeclaredAsMetresPerSecondSquared) {
  std::vector<PositionSummary> poses = CleanRun().poses;
  for (PositionSummary& p : poses) {
    for (int c = 0; c < 3; ++c) p.channels[c].mean /= 9.80665;
  }
  ExpectRefused(poses, {}, "the readings look like g: set accel_unit=g");
}

TEST(SixPositionTest, RefusesAPoseTiltedFarFromVertical) {
  std::vector<PositionSummary> poses = CleanRun().poses;
  const int plus_y = IndexOf(poses, 1, 1);
  const double g = poses[plus_y].channels[1].mean;
  poses[plus_y].channels[1].mean = g * std::cos(0.3);  // 17 degrees
  poses[plus_y].channels[2].mean = g * std::sin(0.3);
  ExpectRefused(poses, {}, "m/s2 is 17.2 deg from the nearest axis +y; a six-position pose needs "
                           "one axis within 5.0 deg of vertical");
}

TEST(SixPositionTest, RefusesRecordingsFromTwoDevices) {
  std::vector<PositionSummary> poses = CleanRun().poses;
  for (PositionSummary& p : poses) p.device_id = "037003F3";
  poses[3].device_id = "037003F4";
  ExpectRefused(poses, {}, "must come from one IMU");
}

TEST(SixPositionTest, RefusesOptionsOutOfRange) {
  SixPositionOptions latitude;
  latitude.latitude_deg = 95;
  ExpectRefused(CleanRun().poses, latitude, "field latitude_deg: 95 is outside -90 to 90");
  SixPositionOptions gravity;
  gravity.gravity_m_s2 = 1.0;
  ExpectRefused(CleanRun().poses, gravity, "field gravity_m_s2: 1 is outside 9.7 to 9.9");
  SixPositionOptions height;
  height.height_m = 15000;  // within the CLI's old bound, outside the API's: one bound now
  ExpectRefused(CleanRun().poses, height, "field height_m: 15000 is outside -1000 to 10000");
  SixPositionOptions seed_gravity;
  seed_gravity.mode = Mode::kSeed;
  seed_gravity.gravity_m_s2 = 9.81;
  ExpectRefused(CleanRun().poses, seed_gravity, "field gravity_m_s2 cannot be used with mode seed");
}

TEST(SixPositionTest, SummariesWithoutStdErrorsCalibrateButCannotJudgeTheGyroScale) {
  std::vector<PositionSummary> poses = CleanRun().poses;
  for (PositionSummary& p : poses) {
    for (ChannelSummary& c : p.channels) {
      ChannelSummary mean_only;
      mean_only.mean = c.mean;
      c = mean_only;
    }
  }
  Result<SixPositionCalibration> cal = CalibrateSixPosition(poses, {});
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  EXPECT_FALSE(cal->accelerometer.bias_std_error.has_value());
  EXPECT_FALSE(cal->gyroscope.scale_factor_observable);
  EXPECT_NE(cal->gyroscope.scale_factor_note.find("no standard errors"), std::string::npos);
}

}  // namespace
}  // namespace imucal
