// Lab records through the real service: versioned profiles that devices inherit,
// as found / as left with verdicts on simulated devices with known errors, due
// dates and the fleet's filters, and certificates read back with poppler-utils.
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "domain/certificate.h"
#include "tests/server/service_fixture.h"

namespace imucal::testing {
namespace {

using nlohmann::json;

// A model profile: accelerometer bias within 0.01 m/s², judged with a guard band.
constexpr const char* kModelProfile =
    R"({"owner": "Fleet ops", "calibration_interval_days": 365, "decision_rule": "guarded",
        "tolerances": {"accelerometer": {"bias_m_s2": 0.01, "scale_factor": 0.01,
                                         "misalignment_rad": 0.02},
                       "gyroscope": {"bias_rad_s": 0.05}}})";

// Six exports of the IMU `imu` whose headers name its product code.
RunFiles Exports(const ImuErrorModel& imu, std::uint64_t seed, const std::string& device,
                 const std::string& product_code = "MTi-630") {
  SixPositionSimulation sim;
  sim.seed = seed;
  sim.seconds = 20;
  sim.device_id = device;
  RunFiles run;
  int i = 0;
  for (SimulatedPose& p : SimulateSixPosition(imu, sim)) {
    p.table.product_code = product_code;
    run.files.push_back({"pose" + std::to_string(i++) + ".txt", WriteXsensText(p.table, {})});
  }
  return run;
}

// Runs the command, returning what it printed; a failure when it exits non-zero.
std::string Output(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) {
    ADD_FAILURE() << "cannot run " << command;
    return out;
  }
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, n);
  EXPECT_EQ(pclose(pipe), 0) << command;
  return out;
}

class LabRecordsTest : public ServiceTest {
 protected:
  void SetUp() override {
    ServiceTest::SetUp();
    ASSERT_NO_FATAL_FAILURE(StartService());
  }

  json UploadOk(const std::string& serial, const RunFiles& files, const std::string& recorded_at) {
    httplib::Result r = Upload(serial, files, {{"recorded_at", recorded_at}, {"operator", "A. Tester"},
                                               {"rig", "cube C-7 on plate P-2"}});
    EXPECT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
    return r ? Json(r) : json();
  }

  void Release(const json& run) {
    httplib::Result r = PostJson("/v1/devices/" + run["device"].get<std::string>() + "/runs/" +
                                     run["run_id"].get<std::string>() + "/release",
                                 "", admin_);
    ASSERT_TRUE(r && r->status == 200) << (r ? r->body : "no answer");
  }

  std::vector<std::string> Serials(const std::string& query) {
    httplib::Result r = Get("/v1/devices" + query, reader_);
    EXPECT_TRUE(r && r->status == 200) << query << ": " << (r ? r->body : "no answer");
    std::vector<std::string> serials;
    if (!r) return serials;
    const json body = Json(r);
    for (const json& d : body["devices"]) serials.push_back(d["serial"]);
    return serials;
  }
};

TEST_F(LabRecordsTest, ProfilesAreVersionedInheritedAndOverridden) {
  const std::string model = "/v1/models/MTi-630/profile";
  EXPECT_EQ(PostJson(model, kModelProfile, writer_)->status, 403);
  httplib::Result first = PostJson(model, kModelProfile, admin_);
  ASSERT_EQ(first->status, 201) << first->body;
  EXPECT_EQ(Json(first)["current"]["version"], 1);
  // The media type as uploads read it: any case, with parameters.
  httplib::Result second = Client().Post(model.c_str(), Auth(admin_),
                                         R"({"calibration_interval_days": 180, "owner": "Lab"})",
                                         "Application/JSON; charset=utf-8");
  ASSERT_EQ(second->status, 201) << second->body;
  const json history = Json(Get(model, reader_));
  EXPECT_EQ(history["current"]["version"], 2);
  ASSERT_EQ(history["versions"].size(), 2u);
  EXPECT_EQ(history["versions"][1]["profile"]["calibration_interval_days"], 365);  // kept, not edited
  EXPECT_EQ(history["current"]["actor"], ParseKeyToken(admin_)->key_id);

  // A device of that model inherits version 2; its own profile overrides one member.
  const json run = UploadOk("SIM00010", Exports(RandomErrorModel(ImuGrade::kMems, 10), 10, "SIM00010"),
                            "2026-06-01T00:00:00Z");
  EXPECT_EQ(run["product_code"], "MTi-630");
  EXPECT_EQ(run["profile"]["sources"]["model"]["version"], 2);
  EXPECT_EQ(run["profile"]["document"]["calibration_interval_days"], 180);
  ASSERT_EQ(PostJson("/v1/devices/SIM00010/profile", R"({"calibration_interval_days": 30})", admin_)->status, 201);
  const json device = Json(Get("/v1/devices/SIM00010/profile", reader_));
  EXPECT_EQ(device["effective"]["profile"]["calibration_interval_days"], 30);
  EXPECT_EQ(device["effective"]["profile"]["owner"], "Lab");
  EXPECT_EQ(device["effective"]["sources"]["device"]["version"], 1);
  EXPECT_EQ(Json(Get("/v1/devices/SIM00010", reader_))["calibration_interval_days"], 30);
}

TEST_F(LabRecordsTest, BadProfilesAreRefusedWithWhereAndNothingIsStored) {
  const std::string model = "/v1/models/MTi-630/profile";
  struct Case {
    const char* body;
    int status;
    const char* says;
  };
  for (const Case& c : {
           Case{R"({"tolerances": {"accelerometer": {"bias": 0.1}}})", 400,
                "profile field tolerances.accelerometer.bias is not known"},
           Case{R"({"tolerances": {"accelerometer": {"bias_m_s2": -1}}})", 422,
                "tolerances.accelerometer.bias_m_s2 must be above 0"},
           Case{R"({"calibration_interval_days": 1.5})", 400, "calibration_interval_days must be a whole number"},
           Case{R"({"decision_rule": "lenient"})", 400, "\"simple\" or \"guarded\""},
           Case{R"({"model": "X"})", 400, "belongs to a device's profile"},
           Case{"{\"owner\": \"a\",\n \"notes\": }", 400, "line 2, column 11"},
           Case{"[1]", 400, "must be a JSON object"},
       }) {
    httplib::Result r = PostJson(model, c.body, admin_);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, c.status) << c.body;
    EXPECT_NE(Json(r)["detail"].get<std::string>().find(c.says), std::string::npos) << r->body;
  }
  httplib::Result text = Client().Post(model.c_str(), Auth(admin_), "{}", "text/plain");
  EXPECT_EQ(text->status, 415);
  EXPECT_EQ(Json(Get(model, reader_))["current"], nullptr);
}

// Three devices of one model (tolerance 0.01 m/s² on the accelerometer bias,
// guarded acceptance), each calibrated, released, and tested again after its
// bias moved by a known amount: not at all, past the tolerance, and to just
// inside it where the uncertainty of the test cannot tell.
TEST_F(LabRecordsTest, AsFoundAndAsLeftOfPassingFailingAndGuardBandDevices) {
  ASSERT_EQ(PostJson("/v1/models/MTi-630/profile", kModelProfile, admin_)->status, 201);
  struct Device {
    std::string serial;
    double moved_x;
    const char* verdict;
  };
  for (const Device& d : {Device{"LAB-PASS", 0, "pass"}, Device{"LAB-FAIL", 0.03, "fail"},
                          Device{"LAB-GUARD", 0.008, "conditional"}}) {
    ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 40);
    const json first = UploadOk(d.serial, Exports(imu, 41, d.serial), "2026-01-10T00:00:00Z");
    // No calibration before: as found is the raw error, judged.
    EXPECT_NE(first["as_found"]["basis"].get<std::string>().find("no correction"), std::string::npos);
    EXPECT_NEAR(first["as_found"]["accelerometer"]["bias"][0].get<double>(),
                first["accelerometer"]["bias"][0].get<double>(), 1e-9);
    ASSERT_NO_FATAL_FAILURE(Release(first));
    imu.accel_bias_m_s2.x() += d.moved_x;
    const json second = UploadOk(d.serial, Exports(imu, 42, d.serial), "2026-07-10T00:00:00Z");
    const json& found = second["as_found"];
    ASSERT_TRUE(found["conformity"].is_object()) << found.dump();
    EXPECT_EQ(found["applied"]["accelerometer"]["run_id"], first["run_id"]);
    const double U = second["uncertainty"]["expanded"]["accelerometer"]["bias"][0];
    EXPECT_GT(U, 0.003);  // the fixture's 0.05° dominates it
    // x = C (u − b_used) = a + C (b_now − b_used): the bias left is the move, through C ≈ I.
    EXPECT_NEAR(found["accelerometer"]["bias"][0].get<double>(), d.moved_x, U / 2) << d.serial;
    json bias_x;
    for (const json& p : found["conformity"]["parameters"]) {
      if (p["parameter"] == "accelerometer.bias.x") bias_x = p;
    }
    ASSERT_TRUE(bias_x.is_object()) << found.dump();
    EXPECT_EQ(bias_x["verdict"], d.verdict) << d.serial << " " << bias_x.dump();
    EXPECT_EQ(bias_x["tolerance"], 0.01);
    EXPECT_EQ(found["conformity"]["decision_rule"], "guarded");
    // Adjusted with the new run's parameters, every parameter is within tolerance.
    EXPECT_EQ(second["as_left"]["conformity"]["verdict"], "pass") << d.serial;
    EXPECT_LT(std::abs(second["as_left"]["accelerometer"]["bias"][0].get<double>()), 1e-9);
  }
  EXPECT_EQ(Serials("?status=failed"), std::vector<std::string>{"LAB-FAIL"});
}

TEST_F(LabRecordsTest, DueDatesAndTheFleetsFilters) {
  ASSERT_EQ(PostJson("/v1/models/MTi-630/profile", kModelProfile, admin_)->status, 201);  // 365 days
  // Within every tolerance as it comes: a device never adjusted is not "failed".
  ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 50);
  imu.accel_bias_m_s2 = {0.002, -0.001, 0.003};
  imu.accel_m = Eigen::Matrix3d::Constant(1e-3);
  imu.gyro_bias_rad_s = {1e-3, -2e-3, 5e-4};
  ASSERT_NO_FATAL_FAILURE(Release(UploadOk("DUE-OLD", Exports(imu, 51, "DUE-OLD"), "2024-01-01T00:00:00Z")));
  ASSERT_NO_FATAL_FAILURE(Release(UploadOk("DUE-NEW", Exports(imu, 52, "DUE-NEW"), "2026-12-01T00:00:00Z")));
  UploadOk("DUE-NONE", Exports(imu, 53, "DUE-NONE"), "2026-12-01T00:00:00Z");
  UploadOk("NO-MODEL", Exports(imu, 54, "NO-MODEL", "OTHER-1"), "2026-12-01T00:00:00Z");

  const json old_device = Json(Get("/v1/devices/DUE-OLD", reader_));
  EXPECT_EQ(old_device["calibrated_at"], "2024-01-01T00:00:00Z");
  EXPECT_EQ(old_device["due_at"], "2024-12-31T00:00:00Z");
  EXPECT_EQ(old_device["calibration_status"], "overdue");
  EXPECT_EQ(Json(Get("/v1/devices/DUE-NEW", reader_))["due_at"], "2027-12-01T00:00:00Z");
  EXPECT_EQ(Json(Get("/v1/devices/NO-MODEL", reader_))["due_at"], nullptr);

  EXPECT_EQ(Serials("?status=overdue"), std::vector<std::string>{"DUE-OLD"});
  EXPECT_EQ(Serials("?status=uncalibrated"), (std::vector<std::string>{"DUE-NONE", "NO-MODEL"}));
  EXPECT_EQ(Serials("?due_before=2027-06-01T00:00:00Z"), std::vector<std::string>{"DUE-OLD"});
  EXPECT_EQ(Serials("?due_before=2028-01-01T00:00:00Z"), (std::vector<std::string>{"DUE-NEW", "DUE-OLD"}));
  // A filtered page holds `limit` matches; its cursor goes on from there.
  const json page = Json(Get("/v1/devices?status=uncalibrated&limit=1", reader_));
  ASSERT_EQ(page["devices"].size(), 1u);
  EXPECT_EQ(page["devices"][0]["serial"], "DUE-NONE");
  EXPECT_EQ(Serials("?status=uncalibrated&limit=1&cursor=" + page["next_cursor"].get<std::string>()),
            std::vector<std::string>{"NO-MODEL"});
  // The fleet in one answer says the same of each device as the list does.
  const json fleet = Json(Get("/v1/fleet", reader_));
  ASSERT_EQ(fleet["count"], 4) << fleet.dump();
  for (const json& d : fleet["devices"]) {
    const json one = Json(Get("/v1/devices/" + d["serial"].get<std::string>(), reader_));
    EXPECT_EQ(d["calibration_status"], one["calibration_status"]) << d.dump();
    EXPECT_EQ(d["due_at"], one["due_at"]) << d.dump();
    EXPECT_EQ(d["flags"], 0) << d.dump();
  }
  EXPECT_EQ(Get("/v1/devices?status=late", reader_)->status, 400);
  EXPECT_EQ(Get("/v1/devices?due_before=next-week", reader_)->status, 400);
}

// The fleet's views are read from the store once per change, however many ask at
// once: four dashboards loading /v1/fleet and four filtered lists together read it
// once (imucal_fleet_reads_total), and all say the same.
TEST_F(LabRecordsTest, TheFleetIsReadOncePerChangeHoweverManyAsk) {
  const auto upload = [&](const std::string& serial) {
    json positions = json::array();
    for (int axis = 0; axis < 3; ++axis) {
      for (double sign : {1.0, -1.0}) {
        json a = {0.01, -0.02, 0.03};
        a[axis] = sign * 9.8127;
        positions.push_back({{"accel_mean", a}, {"gyro_mean", {1e-3, -2e-3, 5e-4}},
                             {"accel_std", {0.006, 0.006, 0.006}},
                             {"gyro_std", {0.0017, 0.0017, 0.0017}}, {"samples", 2000}});
      }
    }
    httplib::Result r = PostJson("/v1/devices/" + serial + "/runs",
                                 json{{"positions", positions}}.dump(), writer_);
    ASSERT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
  };
  for (int i = 0; i < 12; ++i) ASSERT_NO_FATAL_FAILURE(upload("FLEET-" + std::to_string(10 + i)));
  const auto reads = [&] {
    const std::string m = Get("/metrics", "")->body;
    const std::size_t at = m.find("\nimucal_fleet_reads_total ");
    EXPECT_NE(at, std::string::npos) << m;
    return at == std::string::npos ? -1 : std::stoi(m.substr(at + 26));
  };
  const auto ask_together = [&] {
    std::vector<std::thread> clients;
    std::vector<json> answers(8);
    for (int i = 0; i < 8; ++i) {
      clients.emplace_back([&, i] {
        answers[i] = Json(Get(i % 2 ? "/v1/devices?status=uncalibrated&limit=100" : "/v1/fleet",
                              reader_));
      });
    }
    for (std::thread& t : clients) t.join();
    return answers;
  };
  // A PostgreSQL replica learns of its own write twice: at once, and by the write's
  // notification, which may come after the upload's answer. Counting starts once
  // the store's version has held still for 0.2 s.
  const auto settle = [&] {
    Result<std::int64_t> last = service_->store().ChangeVersion();
    for (int i = 0; i < 50; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      Result<std::int64_t> now = service_->store().ChangeVersion();
      if (now.ok() && last.ok() && *now == *last) return;
      last = now;
    }
  };
  settle();
  const int before = reads();
  for (const json& answer : ask_together()) {
    EXPECT_EQ(answer["devices"].size(), 12u) << answer.dump().substr(0, 200);
  }
  EXPECT_EQ(reads(), before + 1);
  ask_together();
  EXPECT_EQ(reads(), before + 1);  // nothing changed: nothing read
  ASSERT_NO_FATAL_FAILURE(upload("FLEET-99"));
  settle();
  for (const json& answer : ask_together()) EXPECT_EQ(answer["devices"].size(), 13u);
  EXPECT_EQ(reads(), before + 2);
}

// A database written by the main before digests were kept (schema 6: no
// calibrations.digest) is migrated, its runs given their digests, and the fleet,
// a device and its drift read the same as they did before.
TEST_F(LabRecordsTest, RunsStoredBeforeDigestsReadTheSameAfterTheMigration) {
  ASSERT_EQ(PostJson("/v1/models/MTi-630/profile", kModelProfile, admin_)->status, 201);
  ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 80);
  ASSERT_NO_FATAL_FAILURE(Release(UploadOk("DIG-FAIL", Exports(imu, 81, "DIG-FAIL"), "2026-01-10T00:00:00Z")));
  UploadOk("DIG-FAIL", Exports(imu, 82, "DIG-FAIL"), "2026-03-10T00:00:00Z");
  imu.accel_bias_m_s2.x() += 0.03;  // out of the profile's tolerance and of drift's
  UploadOk("DIG-FAIL", Exports(imu, 83, "DIG-FAIL"), "2026-07-10T00:00:00Z");
  UploadOk("DIG-NEW", Exports(imu, 84, "DIG-NEW", "OTHER-1"), "2026-07-10T00:00:00Z");
  const auto read = [&] {
    return std::vector<json>{Json(Get("/v1/fleet", reader_)), Json(Get("/v1/devices/DIG-FAIL", reader_)),
                             Json(Get("/v1/devices/DIG-FAIL/drift", reader_)),
                             Json(Get("/v1/devices?status=failed", reader_))};
  };
  const std::vector<json> before = read();
  ASSERT_EQ(before[0]["count"], 2) << before[0].dump();
  EXPECT_EQ(before[1]["calibration_status"], "failed") << before[1].dump();
  ASSERT_EQ(before[0]["devices"][0]["serial"], "DIG-FAIL");
  EXPECT_GT(before[0]["devices"][0]["flags"].get<int>(), 0) << before[0].dump();
  ASSERT_EQ(before[2]["runs"].size(), 3u) << before[2].dump();

  StopService();
  const std::string base = TestPostgresUri();
  const std::string undo = base.empty()
      ? "sqlite3 " + db_path_ + " 'DROP INDEX calibrations_without_digest; "
        "ALTER TABLE calibrations DROP COLUMN digest; PRAGMA user_version = 6;'"
      : "psql '" + db_path_ + "' -qX -v ON_ERROR_STOP=1 -c 'DROP INDEX calibrations_without_digest' "
        "-c 'ALTER TABLE calibrations DROP COLUMN digest' -c 'UPDATE schema_migrations SET version = 6' "
        ">/dev/null";
  Output(undo);
  ASSERT_NO_FATAL_FAILURE(StartService());
  Result<std::vector<StoredRun>> without = service_->store().RunsWithoutDigest(10);
  ASSERT_TRUE(without.ok()) << without.status().message();
  EXPECT_TRUE(without->empty()) << without->size() << " runs left without a digest";
  const std::vector<json> after = read();
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_EQ(after[i], before[i]) << i;
}

// Every value the certificate states, as the run's JSON holds it, printed the
// certificate's way (CertificateValue: to the decimals of its expanded
// uncertainty where it has one).
std::vector<std::string> StatedValues(const json& run) {
  std::vector<std::string> values = {run["device"], run["certificate"]["number"], run["rig"],
                                     run["operator"], run["product_code"]};
  const auto add = [&](const json& v, const json& u) {
    if (!v.is_number()) return;
    values.push_back(CertificateValue(
        v.get<double>(), u.is_number() ? std::optional<double>(u.get<double>()) : std::nullopt));
  };
  const json& U = run["uncertainty"]["expanded"];
  const auto add_block = [&](const json& block) {
    for (const char* sensor : {"accelerometer", "gyroscope"}) {
      for (const char* field : {"bias", "scale_factor"}) {
        for (int i = 0; i < 3; ++i) {
          if (block[sensor][field].is_array()) add(block[sensor][field][i], U[sensor][field][i]);
        }
      }
    }
    const json& m = block["accelerometer"]["misalignment"];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        if (i != j) add(m[i][j], U["accelerometer"]["misalignment"][i][j]);
      }
    }
  };
  add_block(run);
  add_block(run["uncertainty"]["expanded"]);
  add_block(run["as_found"]);
  add_block(run["as_left"]);
  for (const char* block : {"as_found", "as_left"}) {
    for (const json& p : run[block]["conformity"]["parameters"]) add(p["tolerance"], nullptr);
  }
  add(run["gravity_m_s2"], nullptr);
  return values;
}

TEST_F(LabRecordsTest, TheCertificateStatesTheRunsValuesInPdfAndHtml) {
  ASSERT_EQ(PostJson("/v1/models/MTi-630/profile", kModelProfile, admin_)->status, 201);
  const json run = UploadOk("CERT-1", Exports(RandomErrorModel(ImuGrade::kMems, 60), 61, "CERT-1"),
                            "2026-11-02T09:30:00Z");
  const std::string path = "/v1/devices/CERT-1/runs/" + run["run_id"].get<std::string>();
  httplib::Result unreleased = Get(path + "/certificate", reader_);
  EXPECT_EQ(unreleased->status, 409) << unreleased->body;
  ASSERT_NO_FATAL_FAILURE(Release(run));
  const json released = Json(Get(path, reader_));
  ASSERT_TRUE(released["certificate"].is_object()) << released.dump();

  httplib::Result pdf = Get(path + "/certificate", reader_);
  ASSERT_EQ(pdf->status, 200) << pdf->body;
  EXPECT_EQ(pdf->get_header_value("Content-Type"), "application/pdf");
  ASSERT_EQ(pdf->body.substr(0, 5), "%PDF-");
  const std::string file = (dir_ / "certificate.pdf").string();
  std::ofstream(file, std::ios::binary) << pdf->body;
  const std::string text = Output("pdftotext -layout " + file + " -");
  const std::string html =
      Client().Get((path + "/certificate").c_str(),
                   {{"Authorization", "Bearer " + reader_}, {"Accept", "text/html"}})->body;
  const std::vector<std::string> values = StatedValues(released);
  EXPECT_GT(values.size(), 90u);
  for (const std::string& v : values) {
    EXPECT_NE(text.find(v), std::string::npos) << "the PDF does not state " << v;
    EXPECT_NE(html.find(v), std::string::npos) << "the HTML does not state " << v;
  }
  for (const char* words : {"The results relate only to the item calibrated", "guarded",
                            "Date of calibration", "2026-11-02T09:30:00Z", "k = 2"}) {
    EXPECT_NE(text.find(words), std::string::npos) << words;
  }
  // Every font is embedded: pdffonts' "emb" column says yes on each font's line.
  const std::string fonts = Output("pdffonts " + file);
  std::istringstream lines(fonts);
  int font_lines = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.find("TrueType") == std::string::npos && line.find("Type ") == std::string::npos) continue;
    ++font_lines;
    EXPECT_NE(line.find(" yes "), std::string::npos) << line;
  }
  EXPECT_GT(font_lines, 0) << fonts;
  if (const char* keep = std::getenv("IMUCAL_KEEP_CERTIFICATE")) {
    std::ofstream(keep, std::ios::binary) << pdf->body;
  }
}

// A gyroscope model profile for rate tables: scale factor within 0.5 %,
// misalignment within 5 mrad, bias within 0.01 rad/s, guarded acceptance.
constexpr const char* kGyroProfile =
    R"({"owner": "Gyro lab", "decision_rule": "guarded",
        "tolerances": {"gyroscope": {"bias_rad_s": 0.01, "scale_factor": 0.005,
                                     "misalignment_rad": 0.005}}})";

// A six-position upload's budget over the wire: the in-run drift and the
// gyroscope misalignment listed with their bases, the misalignment's bound taken
// from the form (its contribution scales with it) and kept with the run's
// options, and a bound out of range refused with the field named.
TEST_F(LabRecordsTest, SixPositionBudgetsStateTheDriftAndTheGyroMisalignmentBound) {
  const RunFiles files = Exports(RandomErrorModel(ImuGrade::kMems, 12), 12, "SIM00012");
  const auto misalignment = [&](const std::string& bound, const std::string& recorded_at) {
    std::vector<std::pair<std::string, std::string>> fields = {{"recorded_at", recorded_at}};
    if (!bound.empty()) fields.push_back({"gyro_misalignment_mrad", bound});
    httplib::Result r = Upload("SIM00012", files, fields);
    EXPECT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
    const json run = r ? Json(r) : json();
    std::map<std::string, json> by_source;
    for (const json& c : run["uncertainty"]["budget"]) by_source[c["source"]] = c;
    EXPECT_TRUE(by_source.count("in_run_drift")) << run["uncertainty"].dump();
    EXPECT_NE(by_source["in_run_drift"]["basis"].get<std::string>().find("bias random walk"),
              std::string::npos);
    return std::pair<json, json>{run, by_source["gyro_misalignment"]};
  };
  const auto [default_run, by_default] = misalignment("", "2026-02-01T00:00:00Z");
  EXPECT_NE(by_default["basis"].get<std::string>().find("+-2 mrad"), std::string::npos)
      << by_default.dump();
  const auto [wide_run, wide] = misalignment("5", "2026-02-02T00:00:00Z");
  EXPECT_EQ(wide_run["inputs"]["options"]["gyro_misalignment_mrad"], 5) << wide_run["inputs"].dump();
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(wide["gyroscope"]["bias"][k].get<double>(),
                2.5 * by_default["gyroscope"]["bias"][k].get<double>(), 1e-15);
  }
  httplib::Result bad = Upload("SIM00012", files, {{"gyro_misalignment_mrad", "60"}});
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 422);
  EXPECT_NE(bad->body.find("gyro_misalignment_mrad"), std::string::npos) << bad->body;
}

// A device calibrated in six positions and on a rate table, both released, and
// tested on the table again after its x scale factor moved by 1 %: as found (with
// the first table run's gyroscope) it fails on that parameter alone, as left it
// passes. The table run's certificate states its values.
TEST_F(LabRecordsTest, RateTableRunsKeepALabRecordAndGetACertificate) {
  ASSERT_EQ(PostJson("/v1/models/MTi-G-710/profile", kGyroProfile, admin_)->status, 201);
  ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 80);
  imu.gyro_m = Eigen::Matrix3d::Constant(1e-3);
  imu.spike_probability = 0;
  const auto upload = [&](std::uint64_t seed, const std::string& recorded_at) {
    const RateTableSessionFiles s = RateTableSessionOf(imu, seed, "RT-1", "MTi-G-710");
    httplib::Result r = Upload("RT-1", s.files,
                               {{"kind", "rate_table"}, {"manifest", s.manifest.dump()},
                                {"recorded_at", recorded_at}, {"rig", "table T-1"},
                                {"operator", "A. Tester"}, {"reference_rate_uncertainty_ppm", "20"}});
    EXPECT_TRUE(r && r->status == 201) << (r ? r->body : "no answer");
    return r ? Json(r) : json();
  };
  ASSERT_NO_FATAL_FAILURE(Release(UploadOk("RT-1", Exports(imu, 80, "RT-1", "MTi-G-710"),
                                            "2026-02-01T00:00:00Z")));
  const json first = upload(81, "2026-03-01T00:00:00Z");
  ASSERT_TRUE(first["uncertainty"].is_object()) << first.dump();
  EXPECT_EQ(first["uncertainty"]["expanded"]["accelerometer"], nullptr);
  std::set<std::string> sources;
  for (const json& c : first["uncertainty"]["budget"]) sources.insert(c["source"]);
  EXPECT_EQ(sources, (std::set<std::string>{"noise", "reference_rate", "fixture", "temperature",
                                            "in_run_drift"}));
  EXPECT_EQ(first["inputs"]["options"]["reference_rate_uncertainty_ppm"], 20) << first["inputs"].dump();
  // 20 ppm of the reference, doubled, bounds the scale factor's U from below.
  EXPECT_GT(first["uncertainty"]["expanded"]["gyroscope"]["scale_factor"][0].get<double>(), 4e-5);
  EXPECT_EQ(first["profile"]["sources"]["model"]["subject"], "model:MTi-G-710");
  EXPECT_EQ(first["as_left"]["conformity"]["verdict"], "pass") << first["as_left"].dump();
  ASSERT_NO_FATAL_FAILURE(Release(first));

  imu.gyro_m(0, 0) += 0.01;
  const json second = upload(82, "2026-09-01T00:00:00Z");
  const json& found = second["as_found"];
  ASSERT_TRUE(found["conformity"].is_object()) << found.dump();
  EXPECT_EQ(found["applied"]["gyroscope"]["run_id"], first["run_id"]);
  EXPECT_NEAR(found["gyroscope"]["scale_factor"][0].get<double>(), 0.01, 1e-3);
  for (const json& p : found["conformity"]["parameters"]) {
    const bool moved = p["parameter"] == "gyroscope.scale_factor.x";
    EXPECT_EQ(p["verdict"], moved ? "fail" : "pass") << p.dump();
  }
  EXPECT_EQ(found["conformity"]["parameters"].size(), 3u + 3u + 6u);
  EXPECT_EQ(second["as_left"]["conformity"]["verdict"], "pass");
  // Not exactly zero: the correction mixes the rows' residuals and weights.
  EXPECT_LT(std::abs(second["as_left"]["gyroscope"]["scale_factor"][0].get<double>()), 1e-6);

  const std::string path = "/v1/devices/RT-1/runs/" + first["run_id"].get<std::string>();
  const json released = Json(Get(path, reader_));
  httplib::Result pdf = Get(path + "/certificate", reader_);
  ASSERT_EQ(pdf->status, 200) << pdf->body;
  const std::string file = (dir_ / "rate_table.pdf").string();
  std::ofstream(file, std::ios::binary) << pdf->body;
  const std::string text = Output("pdftotext -layout " + file + " -");
  const json& U = released["uncertainty"]["expanded"]["gyroscope"];
  std::vector<std::string> values = {released["certificate"]["number"], "table T-1", "MTi-G-710"};
  for (const char* field : {"bias", "scale_factor"}) {
    for (int i = 0; i < 3; ++i) {
      values.push_back(CertificateValue(released["gyroscope"][field][i], U[field][i].get<double>()));
      values.push_back(CertificateValue(U[field][i], U[field][i].get<double>()));
    }
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (i == j) continue;
      const double u = U["misalignment"][i][j];
      values.push_back(CertificateValue(released["gyroscope"]["misalignment"][i][j], u));
      values.push_back(CertificateValue(u, u));
    }
  }
  for (const std::string& v : values) {
    EXPECT_NE(text.find(v), std::string::npos) << "the PDF does not state " << v << "\n" << text;
  }
  for (const char* words : {"rate table", "reference_rate", "gyroscope misalignment xy"}) {
    EXPECT_NE(text.find(words), std::string::npos) << words;
  }
  EXPECT_EQ(text.find("accelerometer bias"), std::string::npos);
}

// An Allan run of an IMU with known noise, judged against its device's limits: a
// gyroscope angle random walk limit twice the simulated density passes, an
// accelerometer velocity random walk limit half of it fails, each with the U of its
// chi-square interval.
TEST_F(LabRecordsTest, AllanRunsJudgeTheirNoiseTermsAgainstTheProfilesLimits) {
  ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 90);
  imu.spike_probability = 0;
  const json limits = {{"decision_rule", "guarded"},
                       {"tolerances", {{"gyroscope", {{"random_walk", 2 * imu.gyro_noise_density}}},
                                       {"accelerometer", {{"random_walk", imu.accel_noise_density / 2}}}}}};
  ASSERT_EQ(PostJson("/v1/devices/NOISE-1/profile", limits.dump(), admin_)->status, 201);
  StaticSimulation sim;
  sim.seconds = 1200;
  sim.rate_hz = 10;
  sim.seed = 91;
  sim.device_id = "NOISE-1";
  RunFiles files;
  files.files.push_back({"static.txt", WriteXsensText(SimulateStatic(imu, sim), {})});
  httplib::Result r = Upload("NOISE-1", files, {{"kind", "allan"}});
  ASSERT_EQ(r->status, 201) << r->body;
  const json run = Json(r);
  ASSERT_TRUE(run["conformity"].is_object()) << run.dump();
  EXPECT_EQ(run["conformity"]["verdict"], "fail");
  EXPECT_EQ(run["profile"]["sources"]["device"]["version"], 1);
  std::set<std::string> judged;
  for (const json& p : run["conformity"]["parameters"]) {
    const std::string id = p["parameter"];
    judged.insert(id);
    EXPECT_EQ(p["verdict"], id.starts_with("gyroscope") ? "pass" : "fail") << p.dump();
    const std::string channel = std::string(id.starts_with("gyroscope") ? "Gyr_" : "Acc_") +
                                char(std::toupper(id.back()));
    const json& term = run["channels"][channel]["noise_terms"]["random_walk"];
    EXPECT_EQ(p["value"], term["value"]) << id;
    EXPECT_NEAR(p["expanded_uncertainty"].get<double>(),
                term["high"].get<double>() - term["low"].get<double>(), 1e-15) << id;
  }
  EXPECT_EQ(judged, (std::set<std::string>{"accelerometer.random_walk.x", "accelerometer.random_walk.y",
                                           "accelerometer.random_walk.z", "gyroscope.random_walk.x",
                                           "gyroscope.random_walk.y", "gyroscope.random_walk.z"}));
}

// Names as labs write them: a rig in Chinese, an operator of 128 "é", a product
// code of 64 characters (the longest accepted) with no space. Each is wrapped
// between whole characters (cairo refuses a string cut inside one and then draws
// nothing); a text part that is not UTF-8, and a product code of 6,000
// characters, are refused at upload, saying where.
TEST_F(LabRecordsTest, CertificatesDrawAnyNameBetweenWholeCharacters) {
  std::string rig, name;
  for (int i = 0; i < 70; ++i) rig += "\xE6\xB5\x8B";  // 测
  for (int i = 0; i < 128; ++i) name += "\xC3\xA9";     // é
  const RunFiles long_code =
      Exports(RandomErrorModel(ImuGrade::kMems, 80), 81, "UTF-1", std::string(6000, 'P'));
  httplib::Result too_long = Upload("UTF-1", long_code);
  ASSERT_EQ(too_long->status, 422) << too_long->body;
  EXPECT_NE(too_long->body.find(":18: ProductCode is 6000 bytes long; at most 64 are accepted"),
            std::string::npos) << too_long->body;
  const std::string product(64, 'P');
  const RunFiles files = Exports(RandomErrorModel(ImuGrade::kMems, 80), 81, "UTF-1", product);
  httplib::Result bad = Upload("UTF-1", files, {{"operator", "Ana \xFF"}, {"rig", rig}});
  ASSERT_EQ(bad->status, 400) << bad->body;
  EXPECT_NE(bad->body.find("field operator: byte 5 (0xFF) is not UTF-8"), std::string::npos)
      << bad->body;
  httplib::Result r = Upload("UTF-1", files, {{"operator", name}, {"rig", rig}});
  ASSERT_EQ(r->status, 201) << r->body;
  const json run = Json(r);
  ASSERT_NO_FATAL_FAILURE(Release(run));
  httplib::Result pdf = Get("/v1/devices/UTF-1/runs/" + run["run_id"].get<std::string>() +
                                "/certificate",
                            reader_);
  ASSERT_EQ(pdf->status, 200) << pdf->body;
  const std::string file = (dir_ / "names.pdf").string();
  std::ofstream(file, std::ios::binary) << pdf->body;
  // pdftotext keeps each drawn line: the names' characters, line by line, all there.
  const std::string text = Output("pdftotext " + file + " -");
  const auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos;
         at = text.find(what, at + what.size())) {
      ++n;
    }
    return n;
  };
  EXPECT_GE(count("\xE6\xB5\x8B"), 70u) << text;
  EXPECT_GE(count("\xC3\xA9"), 128u) << text;
  EXPECT_GE(count("P"), 64u);
  EXPECT_EQ(text.find("\xEF\xBF\xBD"), std::string::npos) << "a character was cut";
}

// A released run rejected later: its certificate is withdrawn (410), in both
// forms, with the reason first; the HTML carries a policy that runs nothing.
TEST_F(LabRecordsTest, ACertificateIsWithdrawnWhenItsRunIsRejected) {
  const json run = UploadOk("GONE-1", Exports(RandomErrorModel(ImuGrade::kMems, 90), 91, "GONE-1"),
                            "2026-11-03T08:00:00Z");
  const std::string path = "/v1/devices/GONE-1/runs/" + run["run_id"].get<std::string>();
  ASSERT_NO_FATAL_FAILURE(Release(run));
  const auto html = [&] {
    return Client().Get((path + "/certificate").c_str(),
                        {{"Authorization", "Bearer " + reader_}, {"Accept", "text/html"}});
  };
  httplib::Result before = html();
  ASSERT_EQ(before->status, 200) << before->body;
  EXPECT_EQ(before->get_header_value("Content-Security-Policy").rfind("default-src 'none';", 0),
            0u);
  EXPECT_EQ(before->body.find("WITHDRAWN"), std::string::npos);

  const std::string reason = R"({"reason": "the fixture was found loose"})";
  ASSERT_EQ(PostJson(path + "/reject", reason, admin_)->status, 200);
  httplib::Result after = html();
  EXPECT_EQ(after->status, 410) << after->body;
  EXPECT_NE(after->body.find("Calibration certificate - WITHDRAWN"), std::string::npos);
  EXPECT_NE(after->body.find("the fixture was found loose"), std::string::npos) << after->body;
  httplib::Result pdf = Get(path + "/certificate", reader_);
  EXPECT_EQ(pdf->status, 410);
  ASSERT_EQ(pdf->body.substr(0, 5), "%PDF-");
  const std::string file = (dir_ / "withdrawn.pdf").string();
  std::ofstream(file, std::ios::binary) << pdf->body;
  const std::string text = Output("pdftotext -layout " + file + " -");
  EXPECT_NE(text.find("WITHDRAWN"), std::string::npos) << text;
  EXPECT_NE(text.find("the fixture was found loose"), std::string::npos) << text;
  EXPECT_LT(text.find("the fixture was found loose"), text.find("Item calibrated"))
      << "the reason comes first";
}

// An issued certificate is a record: rendered at its first request and kept, it is
// the same bytes at every request, a second later (cairo dates each PDF it makes)
// and after a restart, in both forms.
TEST_F(LabRecordsTest, ACertificateIsTheSameBytesAtEveryRequest) {
  const json run = UploadOk("KEPT-1", Exports(RandomErrorModel(ImuGrade::kMems, 95), 96, "KEPT-1"),
                            "2026-11-05T08:00:00Z");
  ASSERT_NO_FATAL_FAILURE(Release(run));
  const std::string path = "/v1/devices/KEPT-1/runs/" + run["run_id"].get<std::string>() +
                           "/certificate";
  const auto pdf = [&] { return Get(path, reader_)->body; };
  const auto html = [&] {
    return Client().Get(path.c_str(), {{"Authorization", "Bearer " + reader_}, {"Accept", "text/html"}})
        ->body;
  };
  const std::string first_pdf = pdf(), first_html = html();
  ASSERT_EQ(first_pdf.substr(0, 5), "%PDF-");
  ASSERT_NE(first_pdf.find("/CreationDate"), std::string::npos) << "the PDF is dated";
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  EXPECT_TRUE(pdf() == first_pdf);
  EXPECT_EQ(html(), first_html);
  StopService();
  StartService();
  EXPECT_TRUE(pdf() == first_pdf);
  EXPECT_EQ(html(), first_html);
}

TEST_F(LabRecordsTest, CertificateNumbersAreUniqueAndKeptByTheirRuns) {
  const ImuErrorModel imu = RandomErrorModel(ImuGrade::kMems, 70);
  const json a1 = UploadOk("NUM-A", Exports(imu, 71, "NUM-A"), "2026-10-01T00:00:00Z");
  const json b1 = UploadOk("NUM-B", Exports(imu, 72, "NUM-B"), "2026-10-01T00:00:00Z");
  const json a2 = UploadOk("NUM-A", Exports(imu, 73, "NUM-A"), "2026-11-01T00:00:00Z");
  std::set<std::string> numbers;
  for (const json* run : {&a1, &b1, &a2, &a1}) {  // a1 released twice
    ASSERT_NO_FATAL_FAILURE(Release(*run));
    const json stored = Json(Get("/v1/devices/" + (*run)["device"].get<std::string>() + "/runs/" +
                                     (*run)["run_id"].get<std::string>(),
                                 reader_));
    numbers.insert(stored["certificate"]["number"].get<std::string>());
  }
  EXPECT_EQ(numbers, (std::set<std::string>{"IMUCAL-000001", "IMUCAL-000002", "IMUCAL-000003"}));
  // A seed-mode run states no uncertainty: released, it still has no certificate.
  httplib::Result seed = Upload("NUM-S", Exports(imu, 74, "NUM-S"), {{"mode", "seed"}});
  ASSERT_EQ(seed->status, 201) << seed->body;
  ASSERT_NO_FATAL_FAILURE(Release(Json(seed)));
  httplib::Result refused =
      Get("/v1/devices/NUM-S/runs/" + Json(seed)["run_id"].get<std::string>() + "/certificate", reader_);
  EXPECT_EQ(refused->status, 422) << refused->body;
  EXPECT_NE(refused->body.find("seed mode"), std::string::npos) << refused->body;
}

}  // namespace
}  // namespace imucal::testing
