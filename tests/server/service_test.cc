// The service end to end: the real imucald service on a loopback port, a real
// SQLite file, HTTP from a real client.
#include <algorithm>
#include <cmath>
#include <regex>
#include <set>

#include <gtest/gtest.h>

#include "core/run_to_run.h"
#include "domain/calibration_json.h"
#include "domain/rfc3339.h"
#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::RunFiles;
using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;
using imucal::testing::SimulatedRunFilesOf;
using nlohmann::json;

// The core's calibration of the same files, as the service must return it. Call
// it under ASSERT_NO_FATAL_FAILURE.
void CoreCalibration(const RunFiles& run, json* out) {
  std::vector<RecordingText> texts;
  for (const auto& [name, content] : run.files) texts.push_back({name, content, std::nullopt});
  Result<std::vector<PositionSummary>> summaries = SummarizeRecordings(texts, {}, {});
  ASSERT_TRUE(summaries.ok()) << summaries.status().message();
  Result<SixPositionCalibration> cal = CalibrateSixPosition(*summaries, {});
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  *out = ToJson(*cal);
}

TEST_F(ServiceTest, UploadAnswers201WithLocationAndTheCoresCalibration) {
  StartService();
  const RunFiles run = SimulatedRunFiles(1);
  httplib::Result r = Upload("SIM00001", run, {{"recorded_at", "2024-03-14T10:00:00Z"},
                                               {"operator", "ana"}});
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const json body = Json(r);
  EXPECT_EQ(r->get_header_value("Location"), "/v1/devices/SIM00001/runs/" +
                                                 body["run_id"].get<std::string>());
  json core;
  ASSERT_NO_FATAL_FAILURE(CoreCalibration(run, &core));
  for (const char* field : {"accelerometer", "gyroscope", "positions", "gravity_m_s2"}) {
    EXPECT_EQ(body[field], core[field]) << field;
  }
  EXPECT_EQ(body["device"], "SIM00001");
  EXPECT_EQ(body["status"], "accepted");
  EXPECT_EQ(body["released"], false);
  EXPECT_EQ(body["recorded_at"], "2024-03-14T10:00:00Z");
  EXPECT_EQ(body["operator"], "ana");
  EXPECT_EQ(body["inputs"]["files"].size(), 6u);
  EXPECT_EQ(body["content_sha256"].get<std::string>().size(), 64u);

  // What GET returns is what the upload answered.
  httplib::Result again = Get(r->get_header_value("Location"), reader_);
  ASSERT_EQ(again->status, 200);
  EXPECT_EQ(Json(again), body);
  Result<TableCounts> counts = service_->store().Counts();
  EXPECT_EQ(counts->runs, 1);
  EXPECT_EQ(counts->calibrations, 1);
  EXPECT_EQ(counts->positions, 6);
  EXPECT_EQ(counts->raw_files, 6);
  EXPECT_EQ(counts->audit, 1);
}

TEST_F(ServiceTest, TheSameContentAgainAnswers200WithTheStoredRunAndStoresNothing) {
  StartService();
  RunFiles run = SimulatedRunFiles(2);
  httplib::Result first = Upload("SIM00001", run);
  ASSERT_EQ(first->status, 201) << first->body;
  // The same files in another order, under other names.
  std::reverse(run.files.begin(), run.files.end());
  for (auto& f : run.files) f.first = "renamed_" + f.first;
  httplib::Result second = Upload("SIM00001", run);
  ASSERT_EQ(second->status, 200) << second->body;
  EXPECT_EQ(Json(second)["run_id"], Json(first)["run_id"]);
  Result<TableCounts> counts = service_->store().Counts();
  EXPECT_EQ(counts->runs, 1);
  EXPECT_EQ(counts->raw_files, 6);
  EXPECT_EQ(counts->audit, 1);
  // Other options make another calibration, so another run.
  httplib::Result seed = Upload("SIM00001", run, {{"mode", "seed"}});
  EXPECT_EQ(seed->status, 201) << seed->body;
}

// recorded_at orders a device's runs: one far in the future would stay its latest
// run forever, and its due date would leave RFC 3339's four-digit years.
TEST_F(ServiceTest, ARecordedAtAfterNowOrBefore1970IsRefusedAndNothingStored) {
  StartService();
  const RunFiles run = SimulatedRunFiles(3);
  httplib::Result future = Upload("SIM00001", run, {{"recorded_at", "9999-12-31T00:00:00Z"}});
  EXPECT_EQ(future->status, 422) << future->body;
  EXPECT_NE(future->body.find("field recorded_at: 9999-12-31T00:00:00Z is later than the server's "
                              "clock"),
            std::string::npos)
      << future->body;
  httplib::Result past = Upload("SIM00001", run, {{"recorded_at", "1969-07-20T20:17:40Z"}});
  EXPECT_EQ(past->status, 422) << past->body;
  EXPECT_NE(past->body.find("is before 1970-01-01T00:00:00Z"), std::string::npos) << past->body;
  EXPECT_EQ(StoredRuns(), 0);
  // A lab clock a few minutes fast is no reason to refuse a run.
  const std::string soon = FormatRfc3339(NowUnixSeconds() + 600);
  httplib::Result ahead = Upload("SIM00001", run, {{"recorded_at", soon}});
  EXPECT_EQ(ahead->status, 201) << ahead->body;
}

TEST_F(ServiceTest, CalibrationLookupHasAStrongETagAnd304) {
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(3))->status, 201);
  httplib::Result r = Get("/v1/devices/SIM00001/calibration", reader_);
  ASSERT_EQ(r->status, 200) << r->body;
  const std::string etag = r->get_header_value("ETag");
  ASSERT_EQ(etag.size(), 34u);
  EXPECT_EQ(etag.front(), '"');
  const json body = Json(r);
  EXPECT_EQ(body["source"], "latest_accepted");
  EXPECT_EQ(body["accelerometer"]["correction"]["matrix"].size(), 3u);
  httplib::Headers headers = Auth(reader_);
  headers.emplace("If-None-Match", etag);
  httplib::Result cached = Client().Get("/v1/devices/SIM00001/calibration", headers);
  EXPECT_EQ(cached->status, 304);
  EXPECT_TRUE(cached->body.empty());
  headers = Auth(reader_);
  headers.emplace("If-None-Match", "\"something-else\"");
  EXPECT_EQ(Client().Get("/v1/devices/SIM00001/calibration", headers)->status, 200);
}

TEST_F(ServiceTest, ReleaseAndRejectChangeWhatIsServed) {
  StartService();
  const std::string first = Json(Upload("SIM00001", SimulatedRunFiles(4),
                                        {{"recorded_at", "2024-01-01T00:00:00Z"}}))["run_id"];
  const std::string second = Json(Upload("SIM00001", SimulatedRunFiles(5),
                                         {{"recorded_at", "2024-02-01T00:00:00Z"}}))["run_id"];
  const auto served = [&] {
    return Json(Get("/v1/devices/SIM00001/calibration", reader_));
  };
  EXPECT_EQ(served()["run_id"], second);
  const std::string base = "/v1/devices/SIM00001/runs/";
  ASSERT_EQ(PostJson(base + first + "/release", "", admin_)->status, 200);
  EXPECT_EQ(served()["run_id"], first);
  EXPECT_EQ(served()["source"], "released");
  EXPECT_EQ(Json(Get(base + first, reader_))["released"], true);
  // Rejecting the released run withdraws it: the latest accepted one is served.
  ASSERT_EQ(PostJson(base + first + "/reject", R"({"reason": "fixture loose"})", admin_)->status,
            200);
  EXPECT_EQ(served()["run_id"], second);
  const json rejected = Json(Get(base + first, reader_));
  EXPECT_EQ(rejected["status"], "rejected");
  EXPECT_EQ(rejected["reject_reason"], "fixture loose");
  ASSERT_EQ(PostJson(base + second + "/reject", R"({"reason": "drifted"})", admin_)->status, 200);
  EXPECT_EQ(Get("/v1/devices/SIM00001/calibration", reader_)->status, 404);
  // Kept, never deleted.
  EXPECT_EQ(StoredRuns(), 2);
  EXPECT_EQ(Json(Get("/v1/devices/SIM00001/runs", reader_))["runs"].size(), 2u);
  // Lookups are cached until the store changes: a new run is served at once.
  const std::string third = Json(Upload("SIM00001", SimulatedRunFiles(6),
                                        {{"recorded_at", "2024-03-01T00:00:00Z"}}))["run_id"];
  EXPECT_EQ(served()["run_id"], third);
  const std::string fourth = Json(Upload("SIM00001", SimulatedRunFiles(7),
                                         {{"recorded_at", "2024-04-01T00:00:00Z"}}))["run_id"];
  EXPECT_EQ(served()["run_id"], fourth);
}

// Five runs of one IMU whose accelerometer and gyroscope biases drift by a known
// amount a day: the drift's differences, repeatability and drift rate are those
// of the truth, within what the runs' own standard errors allow.
TEST_F(ServiceTest, DriftOverFiveRunsOfOneUnitFollowsItsTrueBiases) {
  StartService();
  const ImuErrorModel unit = RandomErrorModel(ImuGrade::kMems, 42);
  const Eigen::Vector3d accel_per_day(2e-3, -1e-3, 5e-4), gyro_per_day(-2e-4, 1e-4, 3e-4);
  const double jitter[5] = {0, 1, -1, 2, -2};  // off the line, in units of 1e-3 m/s2
  std::vector<Eigen::Vector3d> accel_truth, gyro_truth;
  std::vector<std::string> ids(5);
  // Uploaded newest first: the drift orders runs by recorded_at.
  for (int day = 4; day >= 0; --day) {
    ImuErrorModel imu = unit;
    imu.accel_bias_m_s2 += day * accel_per_day + Eigen::Vector3d::Constant(jitter[day] * 1e-3);
    imu.gyro_bias_rad_s += day * gyro_per_day;
    httplib::Result r = Upload("SIM00001", SimulatedRunFilesOf(imu, 100 + day),
                               {{"recorded_at", "2024-01-0" + std::to_string(day + 1) + "T00:00:00Z"}});
    ASSERT_EQ(r->status, 201) << r->body;
    ids[day] = Json(r)["run_id"];
  }
  for (int day = 0; day < 5; ++day) {
    accel_truth.push_back(unit.accel_bias_m_s2 + day * accel_per_day +
                          Eigen::Vector3d::Constant(jitter[day] * 1e-3));
    gyro_truth.push_back(unit.gyro_bias_rad_s + day * gyro_per_day);
  }
  std::vector<json> runs;
  for (const std::string& id : ids) runs.push_back(Json(Get("/v1/devices/SIM00001/runs/" + id, reader_)));
  const auto se = [&](int day, const char* sensor, int axis) {
    return runs[day][sensor]["bias_std_error"][axis].get<double>();
  };
  // The gyroscope's two-position bias also holds the horizontal Earth rate at
  // each pose's unknown heading: up to Omega cos(phi).
  const double heading = 7.292115e-5 * std::cos(52.239 * M_PI / 180);

  httplib::Result r = Get("/v1/devices/SIM00001/drift", reader_);
  ASSERT_EQ(r->status, 200) << r->body;
  const json drift = Json(r);
  EXPECT_EQ(drift["runs"], json(ids));
  ASSERT_EQ(drift["differences"].size(), 4u);
  for (int k = 0; k < 4; ++k) {
    const json& d = drift["differences"][k];
    EXPECT_EQ(d["from_run"], ids[k]);
    EXPECT_EQ(d["to_run"], ids[k + 1]);
    for (int a = 0; a < 3; ++a) {
      const double accel_tol = 5 * std::hypot(se(k, "accelerometer", a), se(k + 1, "accelerometer", a));
      EXPECT_NEAR(d["accelerometer"]["bias"][a].get<double>(),
                  accel_truth[k + 1][a] - accel_truth[k][a], accel_tol) << "difference " << k;
      const double gyro_tol =
          5 * std::hypot(se(k, "gyroscope", a), se(k + 1, "gyroscope", a)) + 2 * heading;
      EXPECT_NEAR(d["gyroscope"]["bias"][a].get<double>(), gyro_truth[k + 1][a] - gyro_truth[k][a],
                  gyro_tol) << "difference " << k;
    }
  }
  // Repeatability (sample std over the runs) and drift rate (least squares, per
  // day) of the truth itself.
  const json& accel = drift["repeatability"]["accelerometer"];
  for (int a = 0; a < 3; ++a) {
    double mean = 0, slope_num = 0, slope_den = 0;
    for (int day = 0; day < 5; ++day) mean += accel_truth[day][a] / 5;
    double ss = 0;
    for (int day = 0; day < 5; ++day) {
      ss += std::pow(accel_truth[day][a] - mean, 2);
      slope_num += (day - 2) * (accel_truth[day][a] - mean);
      slope_den += (day - 2) * (day - 2);
    }
    const double tol = 5 * se(0, "accelerometer", a);
    EXPECT_NEAR(accel["bias_std"][a].get<double>(), std::sqrt(ss / 4), tol) << "axis " << a;
    EXPECT_NEAR(accel["bias_drift_per_day"][a].get<double>(), slope_num / slope_den, tol) << "axis " << a;
    EXPECT_NEAR(accel["bias_mean"][a].get<double>(), mean, tol) << "axis " << a;
  }
  EXPECT_EQ(drift["noise"], json::array());  // no Allan runs
}

TEST_F(ServiceTest, EverythingIsStillThereAfterARestart) {
  StartService();
  httplib::Result r = Upload("SIM00001", SimulatedRunFiles(6));
  ASSERT_EQ(r->status, 201);
  const json before = Json(r);
  ASSERT_EQ(PostJson("/v1/devices/SIM00001/runs/" + before["run_id"].get<std::string>() +
                         "/release", "", admin_)->status, 200);
  StopService();
  StartService();
  httplib::Result after = Get(r->get_header_value("Location"), reader_);
  ASSERT_EQ(after->status, 200) << after->body;
  json expected = before;
  expected["released"] = true;
  ASSERT_TRUE(Json(after)["certificate"].is_object());
  EXPECT_EQ(Json(after)["certificate"]["number"], "IMUCAL-000001");
  expected["certificate"] = Json(after)["certificate"];  // numbered on release
  EXPECT_EQ(Json(after), expected);
  EXPECT_EQ(Json(Get("/v1/devices/SIM00001/calibration", reader_))["source"], "released");
}

TEST_F(ServiceTest, RunsArePagedNewestFirst) {
  StartService();
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(20 + i),
                     {{"recorded_at", "2024-01-0" + std::to_string(i + 1) + "T00:00:00Z"}})
                  ->status,
              201);
  }
  std::vector<std::string> seen;
  std::string path = "/v1/devices/SIM00001/runs?limit=2";
  for (int page = 0; page < 5; ++page) {
    const json body = Json(Get(path, reader_));
    for (const json& run : body["runs"]) seen.push_back(run["recorded_at"]);
    if (body["next_cursor"].is_null()) break;
    path = "/v1/devices/SIM00001/runs?limit=2&cursor=" + body["next_cursor"].get<std::string>();
  }
  EXPECT_EQ(seen, (std::vector<std::string>{"2024-01-05T00:00:00Z", "2024-01-04T00:00:00Z",
                                            "2024-01-03T00:00:00Z", "2024-01-02T00:00:00Z",
                                            "2024-01-01T00:00:00Z"}));
  const json devices = Json(Get("/v1/devices", reader_));
  ASSERT_EQ(devices["devices"].size(), 1u);
  EXPECT_EQ(devices["devices"][0]["runs"], 5);
  EXPECT_EQ(devices["devices"][0]["latest_run"]["recorded_at"], "2024-01-05T00:00:00Z");
}

TEST_F(ServiceTest, PoseSummariesAsJsonCalibrateLikeFiles) {
  StartService();
  json file_result;
  ASSERT_NO_FATAL_FAILURE(CoreCalibration(SimulatedRunFiles(7), &file_result));
  json request = {{"latitude_deg", 52.239}, {"positions", json::array()}};
  for (const json& p : file_result["positions"]) {
    request["positions"].push_back({{"file", p["file"]},
                                    {"accel_mean", p["accel_mean"]},
                                    {"gyro_mean", p["gyro_mean"]},
                                    {"accel_std", p["accel_std"]},
                                    {"gyro_std", p["gyro_std"]},
                                    {"samples", p["samples"]}});
  }
  httplib::Result r = PostJson("/v1/devices/SIM00001/runs", request.dump(), writer_);
  ASSERT_EQ(r->status, 201) << r->body;
  // Same means, so the same estimates; only the standard errors differ (σ/√n
  // instead of batch means).
  EXPECT_EQ(Json(r)["accelerometer"]["bias"], file_result["accelerometer"]["bias"]);
  EXPECT_EQ(Json(r)["accelerometer"]["misalignment"], file_result["accelerometer"]["misalignment"]);
  httplib::Result calibrate = PostJson("/v1/calibrate", request.dump(), writer_);
  ASSERT_EQ(calibrate->status, 200) << calibrate->body;
  EXPECT_EQ(Json(calibrate)["accelerometer"]["bias"], file_result["accelerometer"]["bias"]);
  EXPECT_EQ(StoredRuns(), 1);  // /v1/calibrate stores nothing
}

TEST_F(ServiceTest, HealthAndTheOpenApiDocumentListEveryRoute) {
  StartService();
  EXPECT_EQ(Client().Get("/livez")->status, 200);
  EXPECT_EQ(Client().Get("/readyz")->status, 200);
  httplib::Result r = Client().Get("/openapi.json");
  ASSERT_EQ(r->status, 200);
  const json doc = Json(r);
  EXPECT_EQ(doc["openapi"], "3.1.0");
  std::set<std::pair<std::string, std::string>> documented, served;
  for (const auto& [path, methods] : doc["paths"].items()) {
    for (const auto& [method, operation] : methods.items()) documented.insert({method, path});
  }
  for (const RouteSpec& route : HttpApi::Routes()) served.insert({route.method, route.path});
  EXPECT_EQ(documented, served);
  // And each documented route is really routed: no 404 for the route itself.
  for (const auto& [method, path] : documented) {
    std::string concrete = std::regex_replace(path, std::regex("\\{serial\\}"), "SIM00001");
    concrete = std::regex_replace(concrete, std::regex("\\{run_id\\}"), "1");
    httplib::Result res = method == "get" ? Get(concrete, admin_) : PostJson(concrete, "{}", admin_);
    ASSERT_TRUE(res) << method << " " << path;
    EXPECT_EQ(res->body.find("no such resource"), std::string::npos) << method << " " << path;
  }
}

}  // namespace
}  // namespace imucal
