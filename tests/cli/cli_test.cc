// The imucal binary end to end: simulate, calibrate, drift, apply, and its errors.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/xsens_reader.h"

#include "tests/file_helpers.h"

namespace imucal {
namespace {

using imucal::testing::Slurp;

namespace fs = std::filesystem;

struct Output {
  int exit_code;
  std::string out, err;
};

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("imucal_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `imucal ARGS` with stdout and stderr captured in files.
  Output Imucal(const std::string& args) {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string cmd = std::string(IMUCAL_CLI) + " " + args + " >" + out.string() + " 2>" +
                            err.string() + " </dev/null";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
  }

  // Simulates a run into dir_/NAME and returns its six file paths joined by spaces.
  std::string SimulatedRun(const std::string& name, int seed) {
    const Output o = Imucal("simulate --out " + (dir_ / name).string() + " --seed " +
                            std::to_string(seed) + " --seconds 30");
    EXPECT_EQ(o.exit_code, 0) << o.err;
    std::string files;
    for (const auto& entry : fs::directory_iterator(dir_ / name)) {
      if (entry.path().extension() == ".txt") files += entry.path().string() + " ";
    }
    return files;
  }

  fs::path dir_;
};

TEST_F(CliTest, CalibrateJsonRecoversTheSimulatedTruth) {
  const std::string files = SimulatedRun("run", 2);
  const Output o = Imucal("calibrate --json " + files);
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const nlohmann::json cal = nlohmann::json::parse(o.out);
  const nlohmann::json truth = nlohmann::json::parse(Slurp(dir_ / "run" / "truth.json"));
  for (int k = 0; k < 3; ++k) {
    // An end-to-end check of the plumbing; precision is the core tests' business.
    EXPECT_NEAR(cal["accelerometer"]["bias"][k].get<double>(),
                truth["accelerometer"]["bias"][k].get<double>(), 1e-3);
    EXPECT_NEAR(cal["accelerometer"]["scale_factor"][k].get<double>(),
                truth["accelerometer"]["scale_factor"][k].get<double>(), 1e-4);
    EXPECT_NEAR(cal["gyroscope"]["bias"][k].get<double>(),
                truth["gyroscope"]["bias"][k].get<double>(), 2e-4);
  }
  // Every pose's file is the one the simulation wrote for that orientation.
  for (const nlohmann::json& p : cal["positions"]) {
    EXPECT_EQ(fs::path(p["file"].get<std::string>()).filename().string(),
              truth["files"][p["orientation"].get<std::string>()].get<std::string>());
  }
}

TEST_F(CliTest, CalibrateReportShowsPosesParametersAndVerdicts) {
  const Output o = Imucal("calibrate " + SimulatedRun("run", 3));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  for (const char* expected : {"mode standard", "gravity 9.812684 m/s2 (wgs84", "+x ", "-z ",
                               "scale factor ppm", "misalignment M", "not observable",
                               "x = C (raw - b)"}) {
    EXPECT_NE(o.out.find(expected), std::string::npos) << expected << "\n" << o.out;
  }
}

TEST_F(CliTest, DriftOverThreeRunsDiffersTheSavedResults) {
  std::vector<nlohmann::json> results;
  std::string paths;
  const char* times[3] = {"2024-01-01T00:00:00Z", "2024-01-02T00:00:00Z", "2024-01-04T00:00:00Z"};
  for (int i = 0; i < 3; ++i) {
    const Output o = Imucal("calibrate --json --recorded-at " + std::string(times[i]) + " " +
                            SimulatedRun("run" + std::to_string(i), 10 + i));
    ASSERT_EQ(o.exit_code, 0) << o.err;
    const fs::path path = dir_ / ("result" + std::to_string(i) + ".json");
    std::ofstream(path) << o.out;
    results.push_back(nlohmann::json::parse(o.out));
    paths.insert(0, path.string() + " ");  // given newest first: drift sorts by time
  }
  const Output o = Imucal("drift --json " + paths);
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const nlohmann::json drift = nlohmann::json::parse(o.out);
  ASSERT_EQ(drift["differences"].size(), 2u);
  for (int d = 0; d < 2; ++d) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_DOUBLE_EQ(drift["differences"][d]["accelerometer"]["bias"][k].get<double>(),
                       results[d + 1]["accelerometer"]["bias"][k].get<double>() -
                           results[d]["accelerometer"]["bias"][k].get<double>());
    }
  }
  EXPECT_FALSE(drift["repeatability"]["accelerometer"]["bias_drift_per_day"].is_null());
  EXPECT_TRUE(drift["repeatability"]["accelerometer"]["bias_std"].is_array());
}

TEST_F(CliTest, ApplyCorrectsARecordingToGravity) {
  SimulatedRun("run", 4);
  const nlohmann::json truth = nlohmann::json::parse(Slurp(dir_ / "run" / "truth.json"));
  std::string files;
  for (const auto& e : fs::directory_iterator(dir_ / "run")) {
    if (e.path().extension() == ".txt") files += e.path().string() + " ";
  }
  const Output cal = Imucal("calibrate --json " + files);
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  std::ofstream(dir_ / "cal.json") << cal.out;
  const fs::path minus_y = dir_ / "run" / truth["files"]["-y"].get<std::string>();
  const Output o = Imucal("apply --calibration " + (dir_ / "cal.json").string() + " --out " +
                          (dir_ / "fixed.txt").string() + " " + minus_y.string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  Result<Recording> fixed = ReadXsensText(Slurp(dir_ / "fixed.txt"), "fixed.txt", {});
  ASSERT_TRUE(fixed.ok()) << fixed.status().message();
  double mean[3] = {0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    for (double v : fixed->channels[a]) mean[a] += v / fixed->size();
  }
  const double g = cal.out.empty() ? 0 : nlohmann::json::parse(cal.out)["gravity_m_s2"].get<double>();
  EXPECT_NEAR(mean[0], 0, 2e-3);
  EXPECT_NEAR(mean[1], -g, 2e-3);
  EXPECT_NEAR(mean[2], 0, 2e-3);
}

TEST_F(CliTest, ErrorsGoToStderrWithNonZeroExit) {
  const std::string files = SimulatedRun("run", 5);
  const std::string five = files.substr(0, files.rfind(' ', files.size() - 2));
  const std::string bad_result = (dir_ / "bad.json").string();
  std::ofstream(bad_result) << R"({"accelerometer": {"bias": [1, 2]}})";
  const struct {
    std::string args;
    int exit_code;
    std::string expected;
  } cases[] = {
      {"calibrate /nonexistent.txt", 1, "/nonexistent.txt: cannot open: No such file"},
      {"calibrate --latitude 5 " + files, 2, "unknown flag --latitude"},
      {"calibrate --latitude-deg north " + files, 2, "field latitude_deg: 'north' is not a number"},
      {"calibrate " + five, 1, "a six-position test needs six recordings"},
      {"calibrate --accel-unit g " + files, 1, "the readings look like m/s2: set accel_unit=m/s2"},
      {"calibrate --mode seed --gravity-m-s2 9.81 " + files, 1, "cannot be used with mode seed"},
      {"calibrate --mode fast " + files, 2, "field mode: 'fast' is not one of standard, seed"},
      {"calibrate up=" + (dir_ / "run" / "truth.json").string(), 2,
       "the label before '=' must be one of +x -x +y -y +z -z"},
      {"calibrate " + (dir_ / "run" / "truth.json").string(), 1, "truth.json:1: no column for Acc_X"},
      {"drift " + bad_result + " " + bad_result, 1,
       "bad.json: field accelerometer.bias must be an array of 3 numbers"},
      {"drift " + (dir_ / "run" / "truth.json").string(), 1,
       "run-to-run statistics need at least two runs; got 1"},
      {"apply " + files, 2, "needs --calibration and one FILE"},
      {"frobnicate", 2, "unknown command 'frobnicate'"},
  };
  for (const auto& c : cases) {
    const Output o = Imucal(c.args);
    EXPECT_EQ(o.exit_code, c.exit_code) << c.args << "\n" << o.err;
    EXPECT_NE(o.err.find(c.expected), std::string::npos) << c.args << "\nstderr: " << o.err;
    EXPECT_TRUE(o.out.empty() || c.args == "frobnicate") << o.out;
  }
}

TEST_F(CliTest, LabelsAreCheckedAgainstTheData) {
  SimulatedRun("run", 6);
  const nlohmann::json truth = nlohmann::json::parse(Slurp(dir_ / "run" / "truth.json"));
  std::string right, wrong;
  for (const char* o : {"+x", "-x", "+y", "-y", "+z", "-z"}) {
    const std::string path = (dir_ / "run" / truth["files"][o].get<std::string>()).string();
    right += std::string(o) + "=" + path + " ";
    wrong += std::string(std::string(o) == "+x" ? "-x" : std::string(o) == "-x" ? "+x" : o) + "=" +
             path + " ";
  }
  EXPECT_EQ(Imucal("calibrate " + right).exit_code, 0);
  const Output o = Imucal("calibrate " + wrong);
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_NE(o.err.find("labelled -x but the data shows +x up"), std::string::npos) << o.err;
}

TEST_F(CliTest, AllanReadsTheNoiseTermsOfALongStaticRecording) {
  // Two hours at 10 Hz; white noise and a rate random walk only, the truth in SI.
  const double n = 2e-4, k = 5e-6;
  const std::string out = (dir_ / "static").string();
  const Output sim = Imucal("simulate --kind allan --out " + out + " --seconds 7200 --rate-hz 10 "
                            "--gyro-n " + std::to_string(n) + " --gyro-b 0 --gyro-k " +
                            std::to_string(k));
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const Output o = Imucal("allan --json " + out + "/static.txt");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_EQ(j["kind"], "allan");
  EXPECT_EQ(j["device_id"], "SIM00001") << "the recording's DeviceId";
  EXPECT_DOUBLE_EQ(j["tau0_s"].get<double>(), 0.1) << "from the header's update rate";
  for (const char* channel : {"Gyr_X", "Gyr_Y", "Gyr_Z"}) {
    const nlohmann::json& terms = j["channels"][channel]["noise_terms"];
    const nlohmann::json& rw = terms["random_walk"];
    ASSERT_TRUE(rw["resolved"].get<bool>()) << terms.dump();
    // Three interval widths: each term is tested for coverage in allan_test.
    const double width = rw["high"].get<double>() - rw["low"].get<double>();
    EXPECT_NEAR(rw["value"].get<double>(), n, 3 * width) << channel;
    EXPECT_EQ(rw["unit"], "rad/s/sqrt(Hz)");
    EXPECT_NEAR(rw["in"]["value"].get<double>(), rw["value"].get<double>() * 180 / M_PI * 60,
                1e-9);
    EXPECT_EQ(rw["in"]["unit"], "deg/sqrt(h)");
    const nlohmann::json& rrw = terms["rate_random_walk"];
    ASSERT_TRUE(rrw["resolved"].get<bool>()) << terms.dump();
    EXPECT_NEAR(rrw["value"].get<double>(), k,
                3 * (rrw["high"].get<double>() - rrw["low"].get<double>()))
        << channel;
  }
  // Kalibr's imu.yaml made offline from the saved result names the device.
  std::ofstream(dir_ / "allan.json") << o.out;
  const Output kalibr = Imucal("export --format kalibr --allan " + (dir_ / "allan.json").string());
  ASSERT_EQ(kalibr.exit_code, 0) << kalibr.err;
  EXPECT_NE(kalibr.out.find("imucal calibration of device SIM00001"), std::string::npos)
      << kalibr.out;
  const Output text = Imucal("allan " + out + "/static.txt");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("N random walk"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("deg/sqrt(h)"), std::string::npos) << text.out;
}

TEST_F(CliTest, RateTableRecoversTheSimulatedGyroscope) {
  const std::string out = (dir_ / "rt").string();
  ASSERT_EQ(Imucal("simulate --kind rate_table --out " + out + " --seed 3").exit_code, 0);
  const nlohmann::json manifest = nlohmann::json::parse(Slurp(out + "/manifest.json"));
  ASSERT_EQ(manifest.size(), 15u);  // 3 axes x (static, +-30, +-100)
  std::string steps;
  for (const nlohmann::json& e : manifest) {
    steps += " --step " + out + "/" + e["file"].get<std::string>() + ":" +
             e["axis"].get<std::string>() + ":" + std::to_string(e["rate_deg_s"].get<double>());
  }
  const Output o = Imucal("ratetable --json" + steps);
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  const nlohmann::json truth = nlohmann::json::parse(Slurp(out + "/truth.json"))["gyroscope"];
  for (int i = 0; i < 3; ++i) {
    const double se = j["gyroscope"]["scale_factor_std_error"][i];
    EXPECT_NEAR(j["gyroscope"]["scale_factor"][i].get<double>(),
                truth["scale_factor"][i].get<double>(), 5 * se + 1e-4);
    for (int k = 0; k < 3; ++k) {
      if (k == i) continue;
      EXPECT_NEAR(j["gyroscope"]["misalignment"][i][k].get<double>(),
                  truth["m"][i][k].get<double>(), 1e-4 + 5 * se);
    }
  }
  const Output text = Imucal("ratetable" + steps);
  EXPECT_NE(text.out.find("Full model"), std::string::npos) << text.out;
  // The manifest that simulate wrote names the same steps.
  const Output listed = Imucal("ratetable --json --manifest " + out + "/manifest.json");
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_EQ(nlohmann::json::parse(listed.out), j);
}

TEST_F(CliTest, AllanAndRateTableRefuseBadInput) {
  const std::string out = (dir_ / "rt").string();
  ASSERT_EQ(Imucal("simulate --kind rate_table --out " + out + " --rates-deg-s 30 "
                   "--no-static-step").exit_code, 0);
  const std::string z_up = out + "/rate_z_30.txt", z_down = out + "/rate_z_-30.txt";
  const std::string triaxial = (dir_ / "acc.txt").string();
  std::ofstream(triaxial) << "0 1 2 3\n0.01 1 2 3\n";
  const std::string bad_axis = (dir_ / "bad_axis.json").string();
  std::ofstream(bad_axis) << R"([{"file": "rt/rate_z_30.txt", "axis": "up", "rate_deg_s": 30}])";
  const struct {
    std::string args;
    int exit_code;
    std::string expected;
  } cases[] = {
      {"allan", 2, "no recordings: give one long static recording"},
      {"allan --rate-hz -5 " + z_up, 2, "field rate_hz: -5 is outside 0.001 to 100000"},
      {"allan --triaxial accel " + triaxial, 1, "2 samples are too few"},
      {"allan --triaxial magnetometer " + triaxial, 2,
       "field triaxial: 'magnetometer' is not one of accel, gyro"},
      {"ratetable", 2, "no steps"},
      {"ratetable --step " + z_up, 2, "expected FILE:AXIS:RATE_DEG_S"},
      {"ratetable --step " + z_up + ":up:30", 2, "the axis must be one of"},
      {"ratetable --step " + z_up + ":+z:fast", 2, "the rate 'fast' is not a number"},
      {"ratetable --step " + z_up + ":+z:30", 1,
       "axis z: every step turns counterclockwise about +z: the opposite direction is needed"},
      {"ratetable --step " + z_up + ":+y:30 --step " + z_down + ":+y:-30", 1,
       "rate_z_30.txt: the manifest says +y up at 30 deg/s, but the IMU turned about its z axis"},
      {"ratetable --manifest " + out + "/manifest.json --step " + z_up + ":+z:30", 2,
       "give --step or --manifest, not both"},
      {"ratetable --manifest " + out + "/none.json", 2, "none.json"},
      {"ratetable --manifest " + triaxial, 2,
       "acc.txt: manifest must be a non-empty JSON array of {\"file\", \"axis\", \"rate_deg_s\"}"},
      {"ratetable --manifest " + bad_axis, 2,
       "bad_axis.json: manifest[0].axis must be one of +x -x +y -y +z -z"},
  };
  for (const auto& c : cases) {
    const Output o = Imucal(c.args);
    EXPECT_EQ(o.exit_code, c.exit_code) << c.args << "\n" << o.err;
    EXPECT_NE(o.err.find(c.expected), std::string::npos) << c.args << "\nstderr: " << o.err;
  }
}

TEST_F(CliTest, MultiPositionCalibratesTheImuTkRecordingInCounts) {
  std::string acc, gyro;
  ASSERT_NO_FATAL_FAILURE(testing::SharedData("imu_tk/xsens_acc.mat", &acc));
  ASSERT_NO_FATAL_FAILURE(testing::SharedData("imu_tk/xsens_gyro.mat", &gyro));
  const std::string files = "--accel " + acc + " --gyro " + gyro;
  const Output o = Imucal("multipos --json --accel-unit counts --gyro-unit counts " + files);
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_EQ(j["kind"], "multi_position");
  EXPECT_GE(j["distinct_orientations"].get<int>(), 9);
  for (int i = 0; i < 3; ++i) {
    // ../shared/data/README.md: about 415 counts per m/s², 4770 per rad/s.
    EXPECT_NEAR(1 / j["accelerometer"]["tedaldi"]["k"][i].get<double>(), 415, 10);
    EXPECT_NEAR(1 / j["gyroscope"]["tedaldi"]["k"][i].get<double>(), 4770, 50);
  }
  EXPECT_EQ(j["accelerometer"]["unit"], "counts");
  const Output wrong = Imucal("multipos " + files);  // m/s2 and rad/s by default
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_NE(wrong.err.find("give --accel-unit counts"), std::string::npos) << wrong.err;
  const Output usage = Imucal("multipos --accel " + acc);
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_NE(usage.err.find("needs --accel FILE and --gyro FILE"), std::string::npos);
  // As in an upload, a measured gravity replaces the site's normal gravity.
  const Output both = Imucal("multipos --json --accel-unit counts --gyro-unit counts "
                             "--gravity-m-s2 9.81 --latitude-deg 45 " + files);
  ASSERT_EQ(both.exit_code, 0) << both.err;
  EXPECT_EQ(nlohmann::json::parse(both.out)["gravity_m_s2"], 9.81);
}

TEST_F(CliTest, ExportWritesAutopilotParametersFromASavedCalibration) {
  const std::string files = SimulatedRun("run", 11);
  const Output cal = Imucal("calibrate --json " + files);
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  const std::string result = (dir_ / "result.json").string();
  std::ofstream(result) << cal.out;
  const nlohmann::json j = nlohmann::json::parse(cal.out);
  const Output px4 = Imucal("export --format px4 --device SIM1 --calibration " + result);
  ASSERT_EQ(px4.exit_code, 0) << px4.err;
  char line[64];
  std::snprintf(line, sizeof line, "CAL_ACC0_ZSCALE\t%.9g\t9",
                j["accelerometer"]["correction"]["matrix"][2][2].get<double>());
  EXPECT_NE(px4.out.find(line), std::string::npos) << px4.out;
  const Output ardupilot = Imucal("export --format ardupilot --calibration " + result);
  EXPECT_NE(ardupilot.out.find("INS_GYROFFS_X,"), std::string::npos) << ardupilot.out;
  const Output kalibr = Imucal("export --format kalibr");
  EXPECT_EQ(kalibr.exit_code, 1);
  EXPECT_NE(kalibr.err.find("no accepted Allan run"), std::string::npos) << kalibr.err;
  const Output bad = Imucal("export --format px4");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("needs --calibration"), std::string::npos) << bad.err;
}

// Δb(T) = Σ c_k (T − T_ref)^k of a {order, reference_temperature_c, coefficients} object.
double ThermalChange(const nlohmann::json& model, int axis, double temperature_c) {
  const double d = temperature_c - model["reference_temperature_c"].get<double>();
  double change = 0, power = 1;
  for (const nlohmann::json& c : model["coefficients"][axis]) {
    power *= d;
    change += c.get<double>() * power;
  }
  return change;
}

TEST_F(CliTest, ThermalRecoversTheSimulatedBiasChangeAndRefusesBadInput) {
  const std::string out = (dir_ / "th").string();
  ASSERT_EQ(Imucal("simulate --kind thermal --out " + out + " --rate-hz 20 --seed 5").exit_code, 0);
  const Output o = Imucal("thermal --json " + out + "/warmup.txt");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const nlohmann::json fit = nlohmann::json::parse(o.out);
  const nlohmann::json truth = nlohmann::json::parse(Slurp(out + "/truth.json"));
  for (const char* sensor : {"accelerometer", "gyroscope"}) {
    const nlohmann::json& f = fit[sensor]["thermal"];
    const nlohmann::json& t = truth[sensor]["thermal"];
    ASSERT_EQ(f["order"], 3);
    const double low = f["temperature_range_c"][0], high = f["temperature_range_c"][1];
    EXPECT_GT(high - low, 40) << sensor;  // -10 towards 35 °C
    for (int a = 0; a < 3; ++a) {
      // Both polynomials' change from the bottom of the range: the fit's reference
      // (the middle of the range) differs from the truth's (25 °C).
      const double span = std::abs(ThermalChange(t, a, high) - ThermalChange(t, a, low));
      for (double temp = low; temp <= high; temp += 5) {
        const double true_change = ThermalChange(t, a, temp) - ThermalChange(t, a, low);
        const double fitted = ThermalChange(f, a, temp) - ThermalChange(f, a, low);
        EXPECT_NEAR(fitted, true_change, 0.02 * span) << sensor << " axis " << a << " at " << temp;
      }
    }
  }
  const Output text = Imucal("thermal --order auto " + out + "/warmup.txt");
  EXPECT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("(bic)"), std::string::npos) << text.out;

  const std::string six = SimulatedRun("six", 2);
  const std::string one_pose = six.substr(0, six.find(' '));
  const struct {
    std::string args;
    int exit_code;
    std::string expected;
  } cases[] = {
      {"thermal " + one_pose, 1,
       std::filesystem::path(one_pose).filename().string() + ": no temperature column"},
      {"thermal --order 7 " + out + "/warmup.txt", 2, "field order: '7' is not one of 1, 2, 3, 4, 5, auto"},
      {"thermal --temperature-lag-s -1 " + out + "/warmup.txt", 2,
       "field temperature_lag_s: -1 is outside 0 to 3600"},
      {"thermal", 2, "no recordings: give one still warm-up"},
  };
  for (const auto& c : cases) {
    const Output r = Imucal(c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << "\nstderr: " << r.err;
  }
}

// A lookup with a thermal model corrects a warm-up for temperature: the gyroscope's
// mean at the cold start and at the warm end agree once the change is removed. The
// export of the same lookup keeps its thermal model.
TEST_F(CliTest, ApplyRemovesTheBiasChangeWithTemperature) {
  const std::string six = (dir_ / "six").string(), warm = (dir_ / "warm").string();
  ASSERT_EQ(Imucal("simulate --out " + six + " --unit 5 --seconds 30 --temperature-c 25").exit_code, 0);
  ASSERT_EQ(Imucal("simulate --kind thermal --out " + warm + " --unit 5 --rate-hz 20").exit_code, 0);
  std::string files;
  for (const auto& entry : fs::directory_iterator(six)) {
    if (entry.path().extension() == ".txt") files += entry.path().string() + " ";
  }
  const Output cal = Imucal("calibrate --json --latitude-deg 52.239 " + files);
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  const Output fit = Imucal("thermal --json " + warm + "/warmup.txt");
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  nlohmann::json lookup = nlohmann::json::parse(cal.out);
  EXPECT_NEAR(lookup["temperature_c"].get<double>(), 25, 0.01);
  const nlohmann::json thermal = nlohmann::json::parse(fit.out);
  lookup["thermal"] = {{"accelerometer", thermal["accelerometer"]["thermal"]},
                       {"gyroscope", thermal["gyroscope"]["thermal"]}};
  const std::string without = (dir_ / "without.json").string(), with = (dir_ / "with.json").string();
  std::ofstream(without) << lookup.dump();
  lookup["calibration_temperature_c"] = lookup["temperature_c"];
  std::ofstream(with) << lookup.dump();

  const Output px4 = Imucal("export --format px4 --calibration " + with);
  ASSERT_EQ(px4.exit_code, 0) << px4.err;
  EXPECT_NE(px4.out.find("\tTC_A0_X0_0\t"), std::string::npos) << px4.out;
  EXPECT_NE(px4.out.find("\tTC_G_ENABLE\t1\t6"), std::string::npos) << px4.out;
  const Output ardupilot = Imucal("export --format ardupilot --calibration " + with);
  ASSERT_EQ(ardupilot.exit_code, 0) << ardupilot.err;
  EXPECT_NE(ardupilot.out.find("INS_TCAL1_ENABLE,1"), std::string::npos) << ardupilot.out;
  const Output unknown = Imucal("export --format px4 --calibration " + without);
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.err.find("biases were measured, and their run"), std::string::npos) << unknown.err;

  const Output refused = Imucal("apply --calibration " + without + " " + warm + "/warmup.txt");
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("calibration_temperature_c is missing or null"), std::string::npos) << refused.err;
  const std::string plain = SimulatedRun("plain", 2);  // no Temperature column
  const Output no_column = Imucal("apply --calibration " + with + " " + plain.substr(0, plain.find(' ')));
  EXPECT_EQ(no_column.exit_code, 1);
  EXPECT_NE(no_column.err.find("no temperature column, and the calibration has a thermal model"),
            std::string::npos) << no_column.err;

  // Gyroscope means of the first and last 5 minutes, raw and corrected.
  const auto ends = [](const std::string& text) {
    Result<Recording> r = ReadXsensText(text, "warmup", {});
    EXPECT_TRUE(r.ok()) << r.status().message();
    const std::size_t n = r->size(), window = 20 * 300;
    Eigen::Vector3d cold = Eigen::Vector3d::Zero(), warm_end = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < window; ++i) {
      for (int a = 0; a < 3; ++a) {
        cold[a] += r->channels[3 + a][i] / window;
        warm_end[a] += r->channels[3 + a][n - 1 - i] / window;
      }
    }
    return (warm_end - cold).eval();
  };
  const Eigen::Vector3d raw = ends(Slurp(warm + "/warmup.txt"));
  const Output corrected = Imucal("apply --calibration " + with + " " + warm + "/warmup.txt");
  ASSERT_EQ(corrected.exit_code, 0) << corrected.err;
  const Eigen::Vector3d after = ends(corrected.out);
  for (int a = 0; a < 3; ++a) {
    EXPECT_GT(std::abs(raw[a]), 3e-3) << "the warm-up moves the bias by a few tenths of a deg/s";
    EXPECT_LT(std::abs(after[a]), 0.05 * std::abs(raw[a])) << "axis " << a;
  }
}

}  // namespace
}  // namespace imucal
