#include "domain/exports.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "domain/lookup.h"
#include "domain/noise_json.h"
#include "domain/thermal_json.h"
#include "tests/core/noise_streams.h"

namespace imucal {
namespace {

using nlohmann::json;

// A lookup with a diagonal correction (what the autopilots can hold) and a known
// off-diagonal term.
json SampleLookup(double off_diagonal = 0) {
  json c = {{"matrix", {{1.002, off_diagonal, 0}, {0, 0.998, 0}, {0, 0, 1.001}}},
            {"offset", {0.03, -0.02, 0.01}}};
  json g = {{"matrix", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}, {"offset", {1e-3, -2e-3, 3e-3}}};
  return {{"device", "SIM1"},
          {"accelerometer", {{"unit", "m/s2"}, {"correction", c}}},
          {"gyroscope", {{"unit", "rad/s"}, {"correction", g}}},
          {"noise", nullptr}};
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::vector<std::string> Split(const std::string& line, char sep) {
  std::vector<std::string> fields;
  std::string f;
  std::istringstream in(line);
  while (std::getline(in, f, sep)) fields.push_back(f);
  return fields;
}

// Applying the exported parameters as the autopilot does, (raw − OFF) · SCALE,
// gives our correction C (raw − b) for a diagonal C. `name(kind, axis)` spells a
// parameter's name, kind being "off", "scale" or "gyro_off".
template <typename Name>
void ExpectAppliesLikeTheCorrection(const std::map<std::string, double>& p, const Name& name) {
  const json l = SampleLookup();
  const double raw[3] = {9.9, -0.3, 0.2};
  for (int i = 0; i < 3; ++i) {
    const char axis = "XYZ"[i];
    const double ours = l["accelerometer"]["correction"]["matrix"][i][i].get<double>() *
                        (raw[i] - l["accelerometer"]["correction"]["offset"][i].get<double>());
    EXPECT_NEAR((raw[i] - p.at(name("off", axis))) * p.at(name("scale", axis)), ours, 1e-8);
    EXPECT_NEAR(p.at(name("gyro_off", axis)),
                l["gyroscope"]["correction"]["offset"][i].get<double>(), 1e-12);
  }
}

// QGroundControl's parameter file: comment lines, then "vehicle component name
// value type", tab-separated, type 9 for floats; the names are PX4's.
TEST(ExportsTest, Px4ParametersFollowQGroundControlsFileAndPx4sConvention) {
  Result<Exported> e = ExportLookup(SampleLookup(0.004), ExportFormat::kPx4);
  ASSERT_TRUE(e.ok()) << e.status().message();
  std::map<std::string, double> params;
  bool header = false;
  for (const std::string& line : Lines(e->body)) {
    if (line == "# Vehicle-Id\tComponent-Id\tName\tValue\tType") header = true;
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = Split(line, '\t');
    ASSERT_EQ(f.size(), 5u) << line;
    EXPECT_EQ(f[0], "1");
    EXPECT_EQ(f[1], "1");
    const bool integer = f[2].ends_with("_ENABLE");
    EXPECT_EQ(f[4], integer ? "6" : "9") << "MAV_PARAM_TYPE_INT32 or _REAL32: " << line;
    params[f[2]] = std::stod(f[3]);
  }
  EXPECT_TRUE(header);
  // With no thermal model, PX4's own thermal compensation is turned off: the
  // offsets are the whole bias (AThermalCalibrationOnTheVehicleIsNotAppliedTwice).
  const std::vector<std::string> names = {"CAL_ACC0_XOFF",   "CAL_ACC0_YOFF",   "CAL_ACC0_ZOFF",
                                          "CAL_ACC0_XSCALE", "CAL_ACC0_YSCALE", "CAL_ACC0_ZSCALE",
                                          "CAL_GYRO0_XOFF",  "CAL_GYRO0_YOFF",  "CAL_GYRO0_ZOFF",
                                          "TC_A_ENABLE",     "TC_G_ENABLE"};
  ASSERT_EQ(params.size(), names.size());
  EXPECT_EQ(params["TC_A_ENABLE"], 0);
  EXPECT_EQ(params["TC_G_ENABLE"], 0);
  for (const std::string& n : names) EXPECT_TRUE(params.count(n)) << n;
  ExpectAppliesLikeTheCorrection(params, [](const std::string& kind, char axis) {
    if (kind == "off") return std::string("CAL_ACC0_") + axis + "OFF";
    if (kind == "scale") return std::string("CAL_ACC0_") + axis + "SCALE";
    return std::string("CAL_GYRO0_") + axis + "OFF";
  });
  EXPECT_NE(e->body.find("misalignment up to 0.004"), std::string::npos) << e->body;
}

TEST(ExportsTest, ArduPilotParametersAreNameCommaValueWithItsNames) {
  Result<Exported> e = ExportLookup(SampleLookup(), ExportFormat::kArduPilot);
  ASSERT_TRUE(e.ok()) << e.status().message();
  std::map<std::string, double> params;
  for (const std::string& line : Lines(e->body)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = Split(line, ',');
    ASSERT_EQ(f.size(), 2u) << line;
    params[f[0]] = std::stod(f[1]);
  }
  ASSERT_EQ(params.size(), 9u);
  ExpectAppliesLikeTheCorrection(params, [](const std::string& kind, char axis) {
    if (kind == "off") return std::string("INS_ACCOFFS_") + axis;
    if (kind == "scale") return std::string("INS_ACCSCAL_") + axis;
    return std::string("INS_GYROFFS_") + axis;
  });
}

// A thermal model of `order` about `reference_c` over [-8.5, 47.2] °C, each term
// of a MEMS size at 20 °C from the reference.
ThermalModel Model(int order, double reference_c, double size) {
  ThermalModel m;
  m.order = order;
  m.reference_temperature_c = reference_c;
  m.temperature_range_c = {-8.5, 47.2};
  for (int a = 0; a < 3; ++a) {
    for (int k = 1; k <= order; ++k) {
      m.coefficients[a].push_back(size * (a % 2 ? -1 : 1) * (1 + 0.3 * a + 0.2 * k) / std::pow(20.0, k));
      m.coefficient_std_errors[a].push_back(0);
    }
  }
  return m;
}

json ThermalLookup(const ThermalModel& accel, const ThermalModel& gyro, json accel_c, json gyro_c) {
  json l = SampleLookup();
  l["thermal"] = {{"accelerometer", ThermalModelJson(accel, "m/s2")},
                  {"gyroscope", ThermalModelJson(gyro, "rad/s")}};
  l["sources"] = {{"accelerometer", {{"run_id", "7"}, {"kind", "six_position"}, {"temperature_c", accel_c}}},
                  {"gyroscope", {{"run_id", "8"}, {"kind", "rate_table"}, {"temperature_c", gyro_c}}},
                  {"thermal", {{"run_id", "9"}, {"kind", "thermal"}, {"temperature_c", nullptr}}}};
  return l;
}

// Name -> value of a parameter file: QGroundControl's (tab-separated, 5 fields)
// or Mission Planner's (NAME,VALUE).
std::map<std::string, double> Parameters(const std::string& body, char separator) {
  std::map<std::string, double> p;
  for (const std::string& line : Lines(body)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = Split(line, separator);
    p[f[separator == '\t' ? 2 : 0]] = std::stod(f[separator == '\t' ? 3 : 1]);
  }
  return p;
}

// ?imu= and the device ids: the instance's names as each stack spells them (PX4
// src/modules/sensors/module.yaml: CAL_ACCn_*, CAL_GYROn_*, CAL_ACCn_ID;
// ArduPilot AP_InertialSensor.cpp var_info: INS_ACCOFFS, INS_ACC2OFFS, INS_ACC_ID,
// INS_ACC2_ID, INS_GYR2OFFS, INS_GYR2_ID), ids as int32 (PX4 type 6).
TEST(ExportsTest, AutopilotFilesNameTheInstanceAndTheSensorsDeviceIds) {
  const ExportTarget second{1, 2818058, 2818059};
  Result<Exported> px4 = ExportLookup(SampleLookup(), ExportFormat::kPx4, second);
  ASSERT_TRUE(px4.ok()) << px4.status().message();
  EXPECT_NE(px4->body.find("1\t1\tCAL_ACC1_ID\t2818058\t6\n"), std::string::npos) << px4->body;
  EXPECT_NE(px4->body.find("1\t1\tCAL_GYRO1_ID\t2818059\t6\n"), std::string::npos) << px4->body;
  const std::map<std::string, double> p = Parameters(px4->body, '\t');
  for (const char* name : {"CAL_ACC1_XOFF", "CAL_ACC1_ZSCALE", "CAL_GYRO1_YOFF"}) {
    EXPECT_EQ(p.count(name), 1u) << name;
  }
  EXPECT_EQ(p.count("CAL_ACC0_XOFF"), 0u);
  EXPECT_EQ(px4->body.find("not set"), std::string::npos) << "both ids given";

  Result<Exported> ardupilot = ExportLookup(SampleLookup(), ExportFormat::kArduPilot, second);
  ASSERT_TRUE(ardupilot.ok());
  const std::map<std::string, double> a = Parameters(ardupilot->body, ',');
  for (const char* name : {"INS_ACC2OFFS_X", "INS_ACC2SCAL_Y", "INS_GYR2OFFS_Z"}) {
    EXPECT_EQ(a.count(name), 1u) << name << "\n" << ardupilot->body;
  }
  EXPECT_EQ(a.at("INS_ACC2_ID"), 2818058);
  EXPECT_EQ(a.at("INS_GYR2_ID"), 2818059);
  EXPECT_NE(ardupilot->body.find("# Reboot after loading: the ids are compared"), std::string::npos);

  // The first IMU: no number in ArduPilot's offsets and ids; the ids not given say
  // what they are for.
  Result<Exported> first = ExportLookup(SampleLookup(), ExportFormat::kArduPilot);
  const std::map<std::string, double> f = Parameters(first->body, ',');
  EXPECT_EQ(f.count("INS_ACCOFFS_X") + f.count("INS_ACCSCAL_X") + f.count("INS_GYROFFS_X"), 3u);
  EXPECT_NE(first->body.find("# INS_ACC_ID and INS_GYR_ID not set"), std::string::npos) << first->body;
  EXPECT_NE(first->body.find("3D Accel calibration needed"), std::string::npos);
  EXPECT_NE(first->body.find("INS_GYR_CAL 1 (the default)"), std::string::npos);
  EXPECT_NE(first->body.find("# No reboot needed"), std::string::npos);
  Result<Exported> px4_first = ExportLookup(SampleLookup(), ExportFormat::kPx4);
  EXPECT_NE(px4_first->body.find("# CAL_ACC0_ID and CAL_GYRO0_ID not set"), std::string::npos);
}

// PX4's thermal calibration on the vehicle leaves the gyroscope's bias at TREF in
// TC_G0_X0 and CAL_GYRO0_xOFF zero (temperature_calibration/gyro.cpp), and
// Gyroscope::Correct subtracts both: raw − thermal − CAL_GYRO0_xOFF. Loaded over
// such a vehicle, a file of offsets that are the whole bias must leave the bias
// subtracted once.
TEST(ExportsTest, AThermalCalibrationOnTheVehicleIsNotAppliedTwice) {
  const json l = SampleLookup();
  std::map<std::string, double> vehicle = {{"TC_G_ENABLE", 1}, {"TC_G0_TREF", 25},
                                           {"TC_G0_TMIN", 0},  {"TC_G0_TMAX", 50}};
  for (int i = 0; i < 3; ++i) {
    vehicle["TC_G0_X0_" + std::to_string(i)] = l["gyroscope"]["correction"]["offset"][i];
    vehicle["TC_G0_X1_" + std::to_string(i)] = 1e-5;
    vehicle["CAL_GYRO0_" + std::string(1, "XYZ"[i]) + "OFF"] = 0;
  }
  for (const auto& [name, value] : Parameters(ExportLookup(l, ExportFormat::kPx4)->body, '\t')) {
    vehicle[name] = value;
  }
  const double temperature_c = 40, rate[3] = {0.1, -0.2, 0.05};
  for (int i = 0; i < 3; ++i) {
    const double raw = rate[i] + l["gyroscope"]["correction"]["offset"][i].get<double>();
    const std::string a = std::to_string(i);
    const double dt = std::clamp(temperature_c, vehicle["TC_G0_TMIN"], vehicle["TC_G0_TMAX"]) -
                      vehicle["TC_G0_TREF"];
    const double thermal =
        vehicle["TC_G_ENABLE"] == 1 ? vehicle["TC_G0_X0_" + a] + vehicle["TC_G0_X1_" + a] * dt : 0;
    const double corrected = raw - thermal - vehicle["CAL_GYRO0_" + std::string(1, "XYZ"[i]) + "OFF"];
    EXPECT_NEAR(corrected, rate[i], 1e-12) << "axis " << i;
  }
}

// PX4 (v1.12 and later, Accelerometer::set_offset and set_scale) loads an
// accelerometer offset or scale only when it moves the one in use by more than 0.01
// (vector length): at boot (0, 0, 0) and (1, 1, 1). The file says which of its
// corrections that leaves unapplied.
TEST(ExportsTest, Px4FilesSayWhichAccelerometerCorrectionsPx4WillNotLoad) {
  json l = SampleLookup();  // scale (1.002, 0.998, 1.001): 0.003 from unity; offsets 0.037
  std::string body = ExportLookup(l, ExportFormat::kPx4)->body;
  EXPECT_NE(body.find("set_scale) load an accelerometer scale\n# only more than 0.01"), std::string::npos)
      << body;
  EXPECT_NE(body.find("this one is\n# 0.003 from it"), std::string::npos) << body;
  EXPECT_EQ(body.find("set_offset)"), std::string::npos) << body;
  l["accelerometer"]["correction"]["matrix"][0][0] = 1.02;
  l["accelerometer"]["correction"]["offset"] = {0.003, 0.002, 0};
  body = ExportLookup(l, ExportFormat::kPx4)->body;
  EXPECT_EQ(body.find("set_scale)"), std::string::npos) << body;
  EXPECT_NE(body.find("set_offset) load an accelerometer offset"), std::string::npos) << body;
  EXPECT_NE(body.find("# Reboot after loading if TC_A_ENABLE or TC_G_ENABLE changed"), std::string::npos);
}

// The autopilots' documented onboard formulas, applied to the exported parameters,
// against imucal's correction Δb(T) − Δb(T_cal) (both clamped to the range), from
// below the range to above it, for orders 1 to 3, references inside and outside
// the range, and calibration temperatures inside, above and below it.
TEST(ExportsTest, ThermalParametersReproduceTheCorrectionAsPx4AndArduPilotApplyThem) {
  const struct {
    int order;
    double reference_c, accel_cal_c, gyro_cal_c;
  } cases[] = {{1, 20.35, 21.7, 21.7}, {2, 12.3, 55, 30.1}, {3, 40, -20, 3.5}, {3, 35, 24.9, 24.9}};
  for (const auto& c : cases) {
    const ThermalModel models[2] = {Model(c.order, c.reference_c, 0.05), Model(c.order, c.reference_c - 3, 0.005)};
    const double cal_c[2] = {c.accel_cal_c, c.gyro_cal_c};
    const json lookup = ThermalLookup(models[0], models[1], cal_c[0], cal_c[1]);
    Result<Exported> px4 = ExportLookup(lookup, ExportFormat::kPx4);
    ASSERT_TRUE(px4.ok()) << px4.status().message();
    Result<Exported> ardupilot = ExportLookup(lookup, ExportFormat::kArduPilot);
    ASSERT_TRUE(ardupilot.ok()) << ardupilot.status().message();
    const std::map<std::string, double> p = Parameters(px4->body, '\t');
    const std::map<std::string, double> a = Parameters(ardupilot->body, ',');
    EXPECT_EQ(p.at("TC_A_ENABLE"), 1);
    EXPECT_EQ(p.at("TC_G_ENABLE"), 1);
    EXPECT_EQ(a.at("INS_TCAL1_ENABLE"), 1);
    EXPECT_NE(px4->body.find("1\t1\tTC_A_ENABLE\t1\t6\n"), std::string::npos) << "an int32";
    for (int s = 0; s < 2; ++s) {
      const std::string tc = s ? "TC_G0_" : "TC_A0_", ins = s ? "GYR" : "ACC";
      const double ap_cal = std::clamp(a.at("INS_" + ins + "1_CALTEMP"), a.at("INS_TCAL1_TMIN"),
                                       a.at("INS_TCAL1_TMAX"));
      for (int axis = 0; axis < 3; ++axis) {
        const std::string ax = std::to_string(axis);
        const auto px4_offset = [&](double t) {  // TemperatureCompensation::calc_thermal_offsets_3D
          const double dt = std::clamp(t, p.at(tc + "TMIN"), p.at(tc + "TMAX")) - p.at(tc + "TREF");
          return p.at(tc + "X0_" + ax) + p.at(tc + "X1_" + ax) * dt + p.at(tc + "X2_" + ax) * dt * dt +
                 p.at(tc + "X3_" + ax) * dt * dt * dt;
        };
        const auto poly = [&](double d) {  // AP_InertialSensor_TCal::polynomial_eval
          const std::string n = "INS_TCAL1_" + ins;
          const std::string x(1, "XYZ"[axis]);
          return (a.at(n + "1_" + x) + (a.at(n + "2_" + x) + a.at(n + "3_" + x) * d) * d) * d * 1e-6;
        };
        const auto ardupilot_offset = [&](double t) {  // what correct_sensor subtracts
          const double clamped = std::clamp(t, a.at("INS_TCAL1_TMIN"), a.at("INS_TCAL1_TMAX"));
          return poly(clamped - 35) - poly(ap_cal - 35);
        };
        double largest = 0;
        for (double t = -30; t <= 70; t += 0.25) {
          largest = std::max(largest, std::abs(models[s].Change(t)[axis] - models[s].Change(cal_c[s])[axis]));
        }
        ASSERT_GT(largest, 0);
        for (double t = -30; t <= 70; t += 0.25) {
          const double ours = models[s].Change(t)[axis] - models[s].Change(cal_c[s])[axis];
          EXPECT_NEAR(px4_offset(t), ours, 1e-6 * largest) << tc << ax << " at " << t << " °C";
          EXPECT_NEAR(ardupilot_offset(t), ours, 1e-6 * largest) << ins << ax << " at " << t << " °C";
        }
      }
    }
  }
}

TEST(ExportsTest, ThermalExportsRefuseAnOrderAbove3AndAnUnknownCalibrationTemperature) {
  for (ExportFormat f : {ExportFormat::kPx4, ExportFormat::kArduPilot}) {
    Result<Exported> order4 = ExportLookup(ThermalLookup(Model(4, 20, 0.05), Model(3, 20, 0.005), 20, 20), f);
    EXPECT_EQ(order4.status().code(), StatusCode::kInvalidInput);
    EXPECT_NE(order4.status().message().find("accelerometer's thermal model (run 9, thermal, its "
                                             "latest accepted; none is released) is of order 4"),
              std::string::npos)
        << order4.status().message();
    EXPECT_NE(order4.status().message().find(
                  "release a run of the device that has it (POST /v1/devices/SIM1/runs/{run_id}/"
                  "release, an admin key), or upload the warm-up again with order=1, 2 or 3"),
              std::string::npos)
        << order4.status().message();
    Result<Exported> unknown = ExportLookup(ThermalLookup(Model(3, 20, 0.05), Model(3, 20, 0.005), 20, nullptr), f);
    EXPECT_EQ(unknown.status().code(), StatusCode::kInvalidInput);
    EXPECT_NE(unknown.status().message().find("gyroscope's biases were measured, and their run (run 8, "
                                              "rate_table, its latest accepted; none is released) "
                                              "has none: release a run of the device that has it"),
              std::string::npos)
        << unknown.status().message();
  }
}

TEST(ExportsTest, AutopilotsRefuseACalibrationInCounts) {
  json l = SampleLookup();
  l["accelerometer"]["unit"] = "counts";
  l["sources"] = {{"accelerometer", {{"run_id", "4"}, {"kind", "multi_position"}, {"source", "released"}}}};
  for (ExportFormat f : {ExportFormat::kPx4, ExportFormat::kArduPilot}) {
    Result<Exported> e = ExportLookup(l, f);
    ASSERT_FALSE(e.ok());
    EXPECT_NE(e.status().message().find("the accelerometer calibration (run 4, multi_position, "
                                        "released) is in ADC counts"),
              std::string::npos)
        << e.status().message();
    EXPECT_NE(e.status().message().find("POST /v1/devices/SIM1/runs/{run_id}/release, an admin "
                                        "key), or upload one computed from readings in SI units"),
              std::string::npos)
        << e.status().message();
  }
}

json Allan(bool walk_resolved) {
  json channels = json::object();
  for (const char* c : {"Acc_X", "Acc_Y", "Acc_Z", "Gyr_X", "Gyr_Y", "Gyr_Z"}) {
    const bool gyro = c[0] == 'G';
    const double n = gyro ? 1e-4 : 1e-3, k = gyro ? 1e-6 : 1e-5;
    json terms = {{"random_walk", {{"resolved", true}, {"value", n * (c[4] == 'Y' ? 2 : 1)}}},
                  {"bias_instability", {{"resolved", true}, {"value", 1e-5}}},
                  {"rate_random_walk", walk_resolved ? json{{"resolved", true}, {"value", k}}
                                                     : json{{"resolved", false},
                                                            {"reason", "too short"}}}};
    channels[c] = {{"unit", gyro ? "rad/s" : "m/s2"}, {"noise_terms", terms}};
  }
  return {{"kind", "allan"}, {"tau0_s", 0.005}, {"channels", channels}};
}

// Kalibr's imu.yaml (its IMU noise model wiki page): exactly these keys.
TEST(ExportsTest, KalibrImuYamlHasTheDocumentedKeysAndTheLargestAxis) {
  json l = SampleLookup();
  l["noise"] = NoiseSummary(Allan(true));
  Result<Exported> e = ExportLookup(l, ExportFormat::kKalibr);
  ASSERT_TRUE(e.ok()) << e.status().message();
  std::map<std::string, std::string> yaml;
  for (const std::string& line : Lines(e->body)) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t colon = line.find(": ");
    ASSERT_NE(colon, std::string::npos) << line;
    std::string value = line.substr(colon + 2);
    value = value.substr(0, value.find("  #"));
    yaml[line.substr(0, colon)] = value;
  }
  const std::map<std::string, std::string> expected = {
      {"accelerometer_noise_density", "0.002"}, {"accelerometer_random_walk", "1.0e-05"},
      {"gyroscope_noise_density", "0.0002"},    {"gyroscope_random_walk", "1.0e-06"},
      {"rostopic", "/imu0"},                    {"update_rate", "200.0"}};
  EXPECT_EQ(yaml, expected);
  // Every number is a float to YAML 1.1 (its float pattern; PyYAML reads "1e-05" as
  // a string).
  const std::regex yaml_float(R"([-+]?([0-9][0-9_]*)?\.[0-9.]*([eE][-+][0-9]+)?)");
  for (const auto& [key, value] : yaml) {
    if (key != "rostopic") {
      EXPECT_TRUE(std::regex_match(value, yaml_float)) << key << ": " << value;
    }
  }
  l["noise"] = NoiseSummary(Allan(false));
  e = ExportLookup(l, ExportFormat::kKalibr);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("did not resolve rate_random_walk of Acc_X (its "
                                      "channels.Acc_X.noise_terms.rate_random_walk says why)"),
            std::string::npos)
      << e.status().message();
  // What fixes it.
  EXPECT_NE(e.status().message().find("release a run of the device that has it (POST "
                                      "/v1/devices/SIM1/runs/{run_id}/release, an admin key), or "
                                      "upload a longer static recording as kind allan"),
            std::string::npos)
      << e.status().message();
  l["noise"] = nullptr;
  EXPECT_NE(ExportLookup(l, ExportFormat::kKalibr).status().message().find(
                "no accepted Allan run: Kalibr's imu.yaml needs the noise densities and random "
                "walks. Upload a static recording of an hour or more as kind allan"),
            std::string::npos);
}

// Issue 23: a vehicle running ArduPilot's own temperature calibration corrects
// from INS_ACC1_CALTEMP; the file sets it to the temperature the offsets were
// measured at whenever their run has one, thermal model or not. PX4 has no such
// parameter.
TEST(ExportsTest, ArduPilotFilesSayTheTemperatureTheOffsetsWereMeasuredAt) {
  json l = SampleLookup();
  l["sources"] = {{"accelerometer", {{"run_id", "7"}, {"kind", "six_position"}, {"temperature_c", 24.5}}},
                  {"gyroscope", {{"run_id", "8"}, {"kind", "rate_table"}, {"temperature_c", 26.25}}}};
  const std::map<std::string, double> p = Parameters(ExportLookup(l, ExportFormat::kArduPilot)->body, ',');
  EXPECT_EQ(p.at("INS_ACC1_CALTEMP"), 24.5);
  EXPECT_EQ(p.at("INS_GYR1_CALTEMP"), 26.25);
  EXPECT_EQ(ExportLookup(l, ExportFormat::kPx4)->body.find("CALTEMP"), std::string::npos);
  l["sources"]["gyroscope"]["temperature_c"] = nullptr;  // its files had no Temperature column
  const std::map<std::string, double> some = Parameters(ExportLookup(l, ExportFormat::kArduPilot)->body, ',');
  EXPECT_EQ(some.count("INS_ACC1_CALTEMP"), 1u);
  EXPECT_EQ(some.count("INS_GYR1_CALTEMP"), 0u);
}

// The filters' own process noise, transcribed: PX4's Ekf::predictCovariance
// (src/modules/ekf2/EKF/covariance.cpp) adds sq(dt * EKF2_GYR_NOISE) to an angle
// increment's variance and sq(dt * EKF2_GYR_B_NOISE) to the rate bias's (likewise
// for the accelerometer); ArduPilot's NavEKF3_core::CovariancePrediction
// (libraries/AP_NavEKF3/AP_NavEKF3_core.cpp) adds sq(dt * _gyrNoise) and, its state
// being the rate bias times dt, sq(sq(dt) * _gyroBiasProcessNoise). The sensor's
// own over one step: N² dt for an increment, K² dt for the rate bias (K² dt³ for
// the bias times dt). They must agree wherever a parameter is not at its range's
// end; one that is says so.
struct EkfStack {
  ExportFormat format;
  char separator;
  double dt_s;
  const char* names[4];  // gyro noise, accel noise, gyro bias noise, accel bias noise
  int bias_power;        // of dt in the bias's process noise: 1 (PX4), 2 (ArduPilot)
  double min[4], max[4];
};
const EkfStack kStacks[] = {
    {ExportFormat::kPx4, '\t', 0.010,
     {"EKF2_GYR_NOISE", "EKF2_ACC_NOISE", "EKF2_GYR_B_NOISE", "EKF2_ACC_B_NOISE"}, 1,
     {0.0001, 0.01, 0, 0}, {0.1, 1.0, 0.01, 0.01}},
    {ExportFormat::kArduPilot, ',', 0.0125,
     {"EK3_GYRO_P_NSE", "EK3_ACC_P_NSE", "EK3_GBIAS_P_NSE", "EK3_ABIAS_P_NSE"}, 2,
     {0.0001, 0.01, 0.00001, 0.00001}, {0.1, 1.0, 0.001, 0.005}},
};

// Whether the exported parameters make each filter's per-step process noise the
// sensor's (`n`, `k`: the largest axis's N and K of the gyroscope [0] and the
// accelerometer [1]), to `tolerance`, or sit at their range's end with a comment.
void ExpectEkfNoise(const std::string& body, const EkfStack& s, const double n[2], const double k[2],
                    double tolerance) {
  const std::map<std::string, double> p = Parameters(body, s.separator);
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(s.names[i]);
    ASSERT_TRUE(p.count(s.names[i])) << body;
    const double v = p.at(s.names[i]), dt = s.dt_s;
    const bool bias = i >= 2;
    const double filter = bias ? std::pow(std::pow(dt, s.bias_power) * v, 2) : std::pow(dt * v, 2);
    const double density = bias ? k[i % 2] : n[i % 2];
    const double sensor = density * density * (bias ? std::pow(dt, 2 * s.bias_power - 1) : dt);
    if (v == s.min[i] || v == s.max[i]) {
      EXPECT_NE(body.find(std::string("# ") + s.names[i] + ": measured "), std::string::npos) << body;
    } else {
      EXPECT_NEAR(filter / sensor, 1, tolerance) << body;
    }
  }
}

TEST(ExportsTest, EkfNoiseGivesEachFilterTheSensorsProcessNoise) {
  json l = SampleLookup();
  l["noise"] = NoiseSummary(Allan(true));
  l["sources"] = {{"noise", {{"run_id", "5"}, {"kind", "allan"}, {"source", "released"}}}};
  // Allan(true): the largest axis (Y) has N 2e-4 rad/s/rt(Hz), 2e-3 m/s2/rt(Hz); K 1e-6, 1e-5.
  const double n[2] = {2e-4, 2e-3}, k[2] = {1e-6, 1e-5};
  for (const EkfStack& s : kStacks) {
    Result<Exported> e = ExportLookup(l, s.format);
    ASSERT_TRUE(e.ok()) << e.status().message();
    ExpectEkfNoise(e->body, s, n, k, 1e-6);
    EXPECT_NE(e->body.find("# EKF noise from the Allan run (run 5, allan, released)"), std::string::npos);
  }
  // ArduPilot's gyro bias: 1e-6 / sqrt(0.0125) = 8.9e-6, below its range's 1e-5.
  Result<Exported> ardupilot = ExportLookup(l, ExportFormat::kArduPilot);
  EXPECT_NE(ardupilot->body.find("# EK3_GBIAS_P_NSE: measured 8.94427191e-06 rad/s^2, outside its "
                                 "range 1e-05 to 0.001: set to 1e-05"),
            std::string::npos)
      << ardupilot->body;
  // An unresolved walk: the bias parameters are left out, and the file says why.
  l["noise"] = NoiseSummary(Allan(false));
  Result<Exported> px4 = ExportLookup(l, ExportFormat::kPx4);
  ASSERT_TRUE(px4.ok());
  EXPECT_EQ(Parameters(px4->body, '\t').count("EKF2_GYR_B_NOISE"), 0u);
  EXPECT_NE(px4->body.find("# EKF2_GYR_B_NOISE not set: the Allan run did not resolve "
                           "rate_random_walk of Gyr_X"),
            std::string::npos)
      << px4->body;
  EXPECT_EQ(Parameters(px4->body, '\t').count("EKF2_GYR_NOISE"), 1u);
  // Without an Allan run, no EKF parameter.
  l["noise"] = nullptr;
  EXPECT_EQ(ExportLookup(l, ExportFormat::kPx4)->body.find("EKF2_"), std::string::npos);
}

// Three hours of a still IMU at 100, 400 and 1000 Hz with known white noise and
// random walk, through the Allan analysis: N within 5 % of the truth, K within
// three of its standard uncertainties, and the exported parameters the filters'
// formula of the measured terms. Issue 23 asks K within 25 %: no estimate can
// promise it here, where the least standard deviation of K from three hours is
// 13.6 % (the Cramér-Rao bound, AllanTest's WalkBound); these give 0.73 to 1.28.
TEST(ExportsTest, EkfNoiseOfSimulatedRecordingsFollowsTheTruth) {
  const double n_true[2] = {1e-4, 1e-3}, k_true[2] = {1e-6, 1e-5};  // gyroscope, accelerometer
  for (const double rate_hz : {100.0, 400.0, 1000.0}) {
    SCOPED_TRACE(rate_hz);
    const double tau0 = 1 / rate_hz;
    const std::size_t samples = static_cast<std::size_t>(3 * 3600 * rate_hz);
    RecordingAllan recording;
    recording.tau0_s = tau0;
    double n[2], k[2];
    for (int sensor = 0; sensor < 2; ++sensor) {
      Result<AllanAnalysis> a = AnalyzeAllan(
          testing::WhiteAndWalk(n_true[sensor], k_true[sensor], tau0, samples, 7 + sensor),
          tau0, "simulated");
      ASSERT_TRUE(a.ok()) << a.status().message();
      ASSERT_TRUE(a->random_walk.resolved && a->rate_random_walk.resolved);
      n[sensor] = a->random_walk.value;
      k[sensor] = a->rate_random_walk.value;
      EXPECT_NEAR(n[sensor] / n_true[sensor], 1, 0.05) << "N of sensor " << sensor;
      const NoiseTerm& walk = a->rate_random_walk;
      EXPECT_LT(std::abs(k[sensor] - k_true[sensor]), 1.5 * (walk.high - walk.low))
          << "K of sensor " << sensor;
      std::printf("%g Hz, sensor %d: N %.4f, K %.3f of the truth\n", rate_hz, sensor,
                  n[sensor] / n_true[sensor], k[sensor] / k_true[sensor]);
      for (int axis = 0; axis < 3; ++axis) recording.channels[3 * (1 - sensor) + axis] = *a;
    }
    json l = SampleLookup();
    l["noise"] = NoiseSummary(ToJson(recording));
    for (const EkfStack& s : kStacks) {
      Result<Exported> e = ExportLookup(l, s.format);
      ASSERT_TRUE(e.ok()) << e.status().message();
      ExpectEkfNoise(e->body, s, n, k, 1e-6);
    }
  }
}

// RFC 4180: CRLF line ends, the same number of fields on every line, a field with
// a comma or quote quoted with its quotes doubled.
// The thermal parameters of the second IMU: PX4's TC_A1_* with TC_A1_ID (matched by
// TemperatureCompensation::set_sensor_id), ArduPilot's INS_TCAL2_* and INS_ACC2_CALTEMP.
TEST(ExportsTest, ThermalParametersAreTheInstancesToo) {
  const json l = ThermalLookup(Model(2, 25, 0.02), Model(1, 25, 1e-3), 24.5, 23.0);
  const ExportTarget second{1, 2818058, std::nullopt};
  const std::map<std::string, double> px4 =
      Parameters(ExportLookup(l, ExportFormat::kPx4, second)->body, '\t');
  EXPECT_EQ(px4.at("TC_A1_ID"), 2818058);
  EXPECT_EQ(px4.count("TC_G1_ID"), 0u) << "no gyroscope id given";
  EXPECT_EQ(px4.count("TC_A1_X0_0") + px4.count("TC_G1_X1_2") + px4.count("TC_A1_TREF"), 3u);
  EXPECT_EQ(px4.at("TC_A_ENABLE"), 1);
  EXPECT_EQ(px4.count("TC_A0_X0_0"), 0u);
  const std::string ardupilot = ExportLookup(l, ExportFormat::kArduPilot, second)->body;
  const std::map<std::string, double> a = Parameters(ardupilot, ',');
  EXPECT_EQ(a.at("INS_TCAL2_ENABLE"), 1);
  EXPECT_EQ(a.count("INS_TCAL2_ACC1_X") + a.count("INS_TCAL2_GYR1_Z"), 2u);
  EXPECT_EQ(a.at("INS_ACC2_CALTEMP"), 24.5);
  EXPECT_EQ(a.at("INS_GYR2_CALTEMP"), 23.0);
  EXPECT_NE(ardupilot.find("INS_TCAL2_ENABLE takes effect at boot"), std::string::npos) << ardupilot;
}

// A file whose settings are the same keeps its ETag when only its comments change
// (here: the run it names), so a fleet polling with If-None-Match re-applies only a
// change; any value changed, or a parameter left out, changes it. The tag is weak.
TEST(ExportsTest, AnExportsTagFollowsWhatItSetsNotItsComments) {
  for (const ExportFormat format : {ExportFormat::kPx4, ExportFormat::kArduPilot}) {
    json l = SampleLookup();
    l["sources"] = {{"accelerometer", {{"run_id", "7"}, {"kind", "six_position"}}}};
    const std::string first = ExportLookup(l, format)->body;
    l["sources"]["accelerometer"]["run_id"] = "8";
    const std::string renamed = ExportLookup(l, format)->body;
    ASSERT_NE(renamed, first);
    EXPECT_EQ(ExportSettingsTag(renamed), ExportSettingsTag(first));
    EXPECT_TRUE(ExportSettingsTag(first).starts_with("W/\""));
    l["accelerometer"]["correction"]["offset"][1] = -0.021;
    EXPECT_NE(ExportSettingsTag(ExportLookup(l, format)->body), ExportSettingsTag(first));
    std::string dropped = first;
    dropped.erase(dropped.rfind('\n', dropped.size() - 2) + 1);  // the last setting left out
    EXPECT_NE(ExportSettingsTag(dropped), ExportSettingsTag(first));
  }
}

TEST(ExportsTest, HistoryCsvFollowsRfc4180) {
  StoredRun a;
  a.run_id = 7;
  a.kind = "six_position";
  a.mode = "standard";
  a.recorded_at_unix_s = 1.7e9;
  a.uploaded_at_unix_s = 1.7e9 + 60;
  a.notes = "fixture \"B\", re-leveled";
  a.calibration_json = R"({"accelerometer": {"bias": [0.1, 0.2, 0.3], "scale_factor": [1e-3, 2e-3, 3e-3]},
                           "gyroscope": {"bias": [1e-4, 2e-4, 3e-4], "scale_factor": null}})";
  StoredRun b = a;
  b.run_id = 8;
  b.kind = "allan";
  b.accepted = false;
  b.reject_reason = "moved";
  b.notes = "";
  b.calibration_json = R"({"kind": "allan"})";
  const std::string csv = HistoryCsv({a, b});
  std::vector<std::string> records;
  for (std::size_t start = 0; start < csv.size();) {
    const std::size_t end = csv.find("\r\n", start);
    ASSERT_NE(end, std::string::npos) << "every record ends in CRLF";
    records.push_back(csv.substr(start, end - start));
    start = end + 2;
  }
  ASSERT_EQ(records.size(), 3u);
  const auto fields = [](const std::string& r) {  // a minimal RFC 4180 field splitter
    std::vector<std::string> out(1);
    bool quoted = false;
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (quoted && r[i] == '"' && i + 1 < r.size() && r[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (r[i] == '"') {
        quoted = !quoted;
      } else if (r[i] == ',' && !quoted) {
        out.emplace_back();
      } else {
        out.back() += r[i];
      }
    }
    return out;
  };
  const std::vector<std::string> header = fields(records[0]);
  ASSERT_EQ(header.size(), 23u);
  EXPECT_EQ(header[0], "run_id");
  EXPECT_EQ(header[7], "accel_bias_x");
  EXPECT_EQ(header[19], "reject_reason");
  const std::vector<std::string> first = fields(records[1]), second = fields(records[2]);
  ASSERT_EQ(first.size(), header.size());
  ASSERT_EQ(second.size(), header.size());
  EXPECT_EQ(first[2], "2023-11-14T22:13:20Z");
  EXPECT_EQ(first[8], "0.2");
  EXPECT_EQ(first[16], "") << "the gyroscope scale factor was not observable";
  EXPECT_EQ(first[22], "fixture \"B\", re-leveled");
  EXPECT_EQ(second[4], "rejected");
  EXPECT_EQ(second[7], "") << "an Allan run has no bias";
  EXPECT_EQ(second[19], "moved");
}

// Text a client sent never starts a cell with what a spreadsheet runs as a formula.
TEST(ExportsTest, HistoryCsvNeutralisesFormulas) {
  StoredRun r;
  r.kind = "six_position";
  r.mode = "standard";
  r.calibration_json = "{}";
  const struct {
    std::string sent, written;
  } cases[] = {{"=HYPERLINK(\"http://x\")", "\"'=HYPERLINK(\"\"http://x\"\")\""},
               {"+1", "'+1"},
               {"-2", "'-2"},
               {"@SUM(A1)", "'@SUM(A1)"},
               {"\tcmd", "'\tcmd"},
               {"plain", "plain"}};
  for (const auto& c : cases) {
    r.operator_name = c.sent;
    const std::string csv = HistoryCsv({r});
    const std::string row = csv.substr(csv.find("\r\n") + 2);
    EXPECT_NE(row.find("," + c.written + ","), std::string::npos) << row;
  }
}

}  // namespace
}  // namespace imucal
