// Allan, rate-table and multi-position runs through the service: stored, shown in
// drift, and composed into the calibration lookup with the run each part came from.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/simulator.h"
#include "core/xsens_writer.h"
#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::RateTableSession;
using imucal::testing::RateTableSessionFiles;
using imucal::testing::RunFiles;
using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;
using nlohmann::json;

// 20 minutes at 10 Hz: short, but N is resolved.
RunFiles StaticFiles(std::uint64_t seed) {
  StaticSimulation sim;
  sim.seconds = 1200;
  sim.rate_hz = 10;
  sim.seed = seed;
  ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, seed);
  imu.spike_probability = 0;
  RunFiles run;
  run.files.push_back({"static.txt", WriteXsensText(SimulateStatic(imu, sim), {})});
  return run;
}

TEST_F(ServiceTest, AnAllanRunIsStoredAndItsNoiseTermsAppearInDriftAndLookup) {
  StartService();
  httplib::Result r = Upload("SIM00001", StaticFiles(1),
                             {{"kind", "allan"}, {"recorded_at", "2024-05-01T00:00:00Z"}});
  ASSERT_EQ(r->status, 201) << r->body;
  const json run = Json(r);
  EXPECT_EQ(run["kind"], "allan");
  const json& gyro_x = run["channels"]["Gyr_X"];
  EXPECT_GT(gyro_x["points"].size(), 20u);
  ASSERT_TRUE(gyro_x["noise_terms"]["random_walk"]["resolved"].get<bool>());
  const double n = gyro_x["noise_terms"]["random_walk"]["value"];

  const json drift = Json(Get("/v1/devices/SIM00001/drift", reader_));
  ASSERT_EQ(drift["noise"].size(), 1u) << drift.dump();
  EXPECT_EQ(drift["noise"][0]["run_id"], run["run_id"]);
  EXPECT_EQ(drift["noise"][0]["channels"]["Gyr_X"]["random_walk"], n);

  // No six-position run yet: nothing to serve.
  EXPECT_EQ(Get("/v1/devices/SIM00001/calibration", reader_)->status, 404);
  const std::string six = Json(Upload("SIM00001", SimulatedRunFiles(2)))["run_id"];
  const json lookup = Json(Get("/v1/devices/SIM00001/calibration", reader_));
  EXPECT_EQ(lookup["run_id"], six);
  EXPECT_EQ(lookup["noise"]["channels"]["Gyr_X"]["random_walk"], n);
  EXPECT_DOUBLE_EQ(lookup["noise"]["update_rate_hz"].get<double>(), 10);
  EXPECT_EQ(lookup["sources"]["noise"]["run_id"], run["run_id"]);
  EXPECT_EQ(lookup["sources"]["noise"]["kind"], "allan");
  EXPECT_EQ(lookup["sources"]["accelerometer"]["run_id"], six);
}

TEST_F(ServiceTest, TheGyroscopeComesFromTheRateTableRunAndEachKindIsReleasedApart) {
  StartService();
  const std::string six = Json(Upload("SIM00001", SimulatedRunFiles(3)))["run_id"];
  json lookup = Json(Get("/v1/devices/SIM00001/calibration", reader_));
  EXPECT_EQ(lookup["sources"]["gyroscope"]["run_id"], six);
  EXPECT_EQ(lookup["gyroscope"]["scale_factor"], nullptr) << "not observable from Earth rate";

  const RateTableSessionFiles session = RateTableSession(3);
  httplib::Result r = Upload("SIM00001", session.files,
                             {{"kind", "rate_table"}, {"manifest", session.manifest.dump()}});
  ASSERT_EQ(r->status, 201) << r->body;
  const json table = Json(r);
  EXPECT_EQ(table["kind"], "rate_table");
  const std::string table_id = table["run_id"];
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(table["gyroscope"]["scale_factor"][i].get<double>(), session.imu.gyro_m(i, i),
                5 * table["gyroscope"]["scale_factor_std_error"][i].get<double>() + 1e-4);
  }

  lookup = Json(Get("/v1/devices/SIM00001/calibration", reader_));
  EXPECT_EQ(lookup["run_id"], six);
  EXPECT_EQ(lookup["sources"]["accelerometer"]["run_id"], six);
  EXPECT_EQ(lookup["sources"]["gyroscope"]["run_id"], table_id);
  EXPECT_EQ(lookup["sources"]["gyroscope"]["kind"], "rate_table");
  EXPECT_EQ(lookup["gyroscope"]["scale_factor"], table["gyroscope"]["scale_factor"]);
  EXPECT_EQ(lookup["gyroscope"]["misalignment"], table["gyroscope"]["misalignment"]);
  EXPECT_EQ(lookup["gyroscope"]["correction"], table["gyroscope"]["correction"]);

  // Releasing the rate-table run leaves the six-position release alone.
  const std::string base = "/v1/devices/SIM00001/runs/";
  ASSERT_EQ(PostJson(base + six + "/release", "", admin_)->status, 200);
  ASSERT_EQ(PostJson(base + table_id + "/release", "", admin_)->status, 200);
  const json device = Json(Get("/v1/devices/SIM00001", reader_));
  EXPECT_EQ(device["released_runs"], json({{"six_position", six}, {"rate_table", table_id}}));
  EXPECT_EQ(device["released_run_id"], six);
  lookup = Json(Get("/v1/devices/SIM00001/calibration", reader_));
  EXPECT_EQ(lookup["sources"]["accelerometer"]["source"], "released");
  EXPECT_EQ(lookup["sources"]["gyroscope"]["source"], "released");
  // Rejecting the rate-table run hands the gyroscope back to the six-position run.
  ASSERT_EQ(PostJson(base + table_id + "/reject", R"({"reason": "table not level"})", admin_)
                ->status,
            200);
  lookup = Json(Get("/v1/devices/SIM00001/calibration", reader_));
  EXPECT_EQ(lookup["sources"]["gyroscope"]["run_id"], six);
}

// A simulated multi-position recording as two imu_tk "t x y z" files.
RunFiles MultiPositionFiles(std::uint64_t seed, bool counts) {
  MultiPositionSimulation sim;
  sim.seed = seed;
  sim.counts = counts;
  const SimulatedMultiPosition s = SimulateMultiPosition(sim);
  RunFiles run;
  run.files.push_back({"acc.txt", WriteTriaxialText(s.accel)});
  run.files.push_back({"gyro.txt", WriteTriaxialText(s.gyro)});
  return run;
}

TEST_F(ServiceTest, AMultiPositionExportOfAnotherDeviceIsRefused) {
  StartService();
  MultiPositionSimulation sim;
  sim.seed = 6;
  const SimulatedMultiPosition s = SimulateMultiPosition(sim);
  XsensTable table;
  table.device_id = "OTHER123";
  table.update_rate_hz = 1 / (s.accel.time_s[1] - s.accel.time_s[0]);
  for (int a = 0; a < 3; ++a) {
    table.columns.push_back({std::string("Acc_") + "XYZ"[a], s.accel.axes[a], 6});
  }
  for (int a = 0; a < 3; ++a) {
    table.columns.push_back({std::string("Gyr_") + "XYZ"[a], s.gyro.axes[a], 6});
  }
  RunFiles run;
  run.files.push_back({"imu.txt", WriteXsensText(table, {})});
  httplib::Result r = Upload("SIM00001", run, {{"kind", "multi_position"}});
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 422) << r->body;
  EXPECT_NE(r->body.find("DeviceId OTHER123"), std::string::npos) << r->body;
  // The accelerometer and the gyroscope from two IMUs.
  XsensTable other = table;
  other.device_id = "SIM00001";
  run.files.push_back({"imu2.txt", WriteXsensText(other, {})});
  r = Upload("SIM00001", run,
             {{"kind", "multi_position"}, {"accel_file", "imu.txt"}, {"gyro_file", "imu2.txt"}});
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 422) << r->body;
  EXPECT_NE(r->body.find("both must come from one IMU"), std::string::npos) << r->body;
  EXPECT_EQ(StoredRuns(), 0);
}

TEST_F(ServiceTest, AMultiPositionRunServesTheAccelerometerAndGyroscope) {
  StartService();
  httplib::Result r = Upload("SIM00001", MultiPositionFiles(5, true),
                             {{"kind", "multi_position"}, {"accel_unit", "counts"},
                              {"gyro_unit", "counts"}, {"accel_file", "acc.txt"},
                              {"gyro_file", "gyro.txt"}});
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  ASSERT_EQ(r->status, 201) << r->body;
  const json run = Json(r);
  EXPECT_EQ(run["kind"], "multi_position");
  EXPECT_EQ(run["accelerometer"]["unit"], "counts");
  const json lookup = Json(Get("/v1/devices/SIM00001/calibration", reader_));
  EXPECT_EQ(lookup["sources"]["accelerometer"]["kind"], "multi_position");
  EXPECT_EQ(lookup["sources"]["gyroscope"]["run_id"], run["run_id"]);
  EXPECT_EQ(lookup["accelerometer"]["correction"], run["accelerometer"]["correction"]);
  EXPECT_EQ(lookup["gyroscope"]["scale_factor_observable"], true);
  // A newer six-position run takes over the accelerometer.
  const std::string six = Json(Upload("SIM00001", SimulatedRunFiles(5)))["run_id"];
  EXPECT_EQ(Json(Get("/v1/devices/SIM00001/calibration", reader_))["sources"]["accelerometer"]
                ["run_id"],
            six);
}

TEST_F(ServiceTest, BadRateTableAndAllanUploadsAreRefusedAndStoreNothing) {
  StartService();
  const RateTableSessionFiles session = RateTableSession(4);
  json wrong_axis = session.manifest;
  wrong_axis[12]["axis"] = "+y";  // step 12 turns about +z at -30 deg/s
  json missing = session.manifest;
  missing.push_back({{"file", "extra.txt"}, {"axis", "+z"}, {"rate_deg_s", 10}});
  json one_way = json::array();
  RunFiles one_way_files;
  for (std::size_t i = 0; i < session.manifest.size(); ++i) {
    if (session.manifest[i]["rate_deg_s"].get<double>() >= 0) {
      one_way.push_back(session.manifest[i]);
      one_way_files.files.push_back(session.files.files[i]);
    }
  }
  const struct {
    const char* what;
    RunFiles files;
    std::vector<std::pair<std::string, std::string>> fields;
    int status;
    std::string detail;
  } cases[] = {
      {"no manifest", session.files, {{"kind", "rate_table"}}, 400,
       "kind rate_table needs the field manifest"},
      {"manifest not JSON", session.files, {{"kind", "rate_table"}, {"manifest", "[{"}}, 400,
       "field manifest must be a non-empty JSON array"},
      {"bad axis", session.files,
       {{"kind", "rate_table"}, {"manifest", R"([{"file": "step0.txt", "axis": "up", "rate_deg_s": 0}])"}},
       400, "field manifest[0].axis must be one of +x -x +y -y +z -z"},
      {"file not uploaded", session.files, {{"kind", "rate_table"}, {"manifest", missing.dump()}},
       422, "the manifest names 'extra.txt', which was not uploaded"},
      {"wrong axis", session.files, {{"kind", "rate_table"}, {"manifest", wrong_axis.dump()}},
       422, "step12.txt: the manifest says +y up at -30 deg/s, but the IMU turned about its z axis"},
      {"one direction", one_way_files, {{"kind", "rate_table"}, {"manifest", one_way.dump()}},
       422, "axis x: every step turns counterclockwise about +x"},
      {"manifest with six_position", SimulatedRunFiles(4), {{"manifest", "[]"}}, 400,
       "part 'manifest' is neither a recording (a part with a filename, as curl -F "
       "'name=@file.txt' sends) nor a field of kind six_position (kind, recorded_at, operator, "
       "rig, notes, mode, latitude_deg"},
      {"seed mode for allan", StaticFiles(4), {{"kind", "allan"}, {"mode", "seed"}}, 400,
       "part 'mode' is neither a recording"},
      {"allan of six files", SimulatedRunFiles(4), {{"kind", "allan"}}, 422,
       "kind allan takes one recording"},
      {"counts for six_position", SimulatedRunFiles(4), {{"accel_unit", "counts"}}, 400,
       "field accel_unit: 'counts' is not one of m/s2, g"},
      {"multi_position without naming the files", MultiPositionFiles(4, false),
       {{"kind", "multi_position"}}, 400, "name the accelerometer's with the field accel_file"},
      {"multi_position in the wrong unit", MultiPositionFiles(4, true),
       {{"kind", "multi_position"}, {"accel_file", "acc.txt"}, {"gyro_file", "gyro.txt"}}, 422,
       "the accelerometer readings do not match their unit"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    httplib::Result r = Upload("SIM00001", c.files, c.fields);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, c.status) << r->body;
    EXPECT_NE(Json(r)["detail"].get<std::string>().find(c.detail), std::string::npos) << r->body;
  }
  EXPECT_EQ(StoredRuns(), 0);
}

}  // namespace
}  // namespace imucal
