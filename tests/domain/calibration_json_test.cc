// JSON mapping: the fields clients depend on, and reading saved results back.
#include "domain/calibration_json.h"

#include <gtest/gtest.h>

#include "core/simulator.h"
#include "core/xsens_reader.h"
#include "core/xsens_writer.h"
#include "tests/eigen_matchers.h"

namespace imucal {
namespace {

using imucal::testing::IsNear;

// A simulated run's calibration in `mode`; call it under ASSERT_NO_FATAL_FAILURE.
void Calibrated(Mode mode, SixPositionCalibration* out) {
  SixPositionSimulation sim;
  sim.seed = 4;
  std::vector<PositionSummary> poses;
  for (const SimulatedPose& p : SimulateSixPosition(RandomErrorModel(ImuGrade::kMems, 4), sim)) {
    Result<Recording> rec = ReadXsensText(WriteXsensText(p.table, {}), Name(p.orientation), {});
    ASSERT_TRUE(rec.ok()) << rec.status().message();
    Result<PositionSummary> s = SummarizePosition(*rec, {});
    ASSERT_TRUE(s.ok()) << s.status().message();
    poses.push_back(*s);
  }
  SixPositionOptions options;
  options.mode = mode;
  Result<SixPositionCalibration> cal = CalibrateSixPosition(poses, options);
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  *out = *cal;
}

TEST(CalibrationJsonTest, HasTheContractFields) {
  SixPositionCalibration cal;
  ASSERT_NO_FATAL_FAILURE(Calibrated(Mode::kStandard, &cal));
  const nlohmann::json j = ToJson(cal);
  EXPECT_EQ(j["mode"], "standard");
  EXPECT_EQ(j["accelerometer"]["bias"].size(), 3u);
  EXPECT_EQ(j["accelerometer"]["scale_factor"].size(), 3u);
  EXPECT_EQ(j["accelerometer"]["misalignment"].size(), 3u);
  EXPECT_EQ(j["accelerometer"]["misalignment"][0].size(), 3u);
  EXPECT_EQ(j["accelerometer"]["correction"]["matrix"].size(), 3u);
  EXPECT_EQ(j["accelerometer"]["correction"]["offset"].size(), 3u);
  EXPECT_EQ(j["gyroscope"]["bias"].size(), 3u);
  EXPECT_TRUE(j["gyroscope"]["scale_factor"].is_null());  // MEMS: not observable
  EXPECT_EQ(j["gyroscope"]["scale_factor_observable"], false);
  EXPECT_DOUBLE_EQ(j["gravity_m_s2"].get<double>(), cal.gravity_m_s2);
  EXPECT_DOUBLE_EQ(j["latitude_deg"].get<double>(), 52.239);
  ASSERT_EQ(j["positions"].size(), 6u);
  const nlohmann::json& p = j["positions"][4];
  EXPECT_EQ(p["file"], "+z");
  EXPECT_EQ(p["orientation"], "+z");
  EXPECT_EQ(p["samples"], 6000);
  EXPECT_TRUE(p["outliers_removed"]["Acc_Z"].is_number_integer());
  EXPECT_EQ(p["accel_mean"].size(), 3u);
  EXPECT_EQ(p["gyro_mean"].size(), 3u);
  EXPECT_DOUBLE_EQ(p["accel_mean"][2].get<double>(), cal.positions[4].summary.accel_mean().z());
}

TEST(CalibrationJsonTest, SavedResultReadsBackAsRunParametersAndCorrections) {
  SixPositionCalibration cal;
  ASSERT_NO_FATAL_FAILURE(Calibrated(Mode::kSeed, &cal));
  nlohmann::json j = ToJson(cal);
  j["recorded_at"] = "2024-03-14T10:22:01Z";
  // Through text, as `imucal drift` and `imucal apply` read it.
  const nlohmann::json saved = nlohmann::json::parse(j.dump());
  Result<RunParameters> run = RunParametersFromJson(saved, "r.json");
  ASSERT_TRUE(run.ok()) << run.status().message();
  EXPECT_EQ(run->run_id, "r.json");
  EXPECT_DOUBLE_EQ(*run->recorded_at_unix_s, 1710411721);
  EXPECT_TRUE(IsNear(run->accel_bias, cal.accelerometer.bias, 0.0));
  EXPECT_TRUE(IsNear(run->accel_scale_factor, cal.accelerometer.scale_factor, 0.0));
  ASSERT_TRUE(run->gyro_scale_factor.has_value());  // seed mode always reports it
  EXPECT_TRUE(IsNear(*run->gyro_scale_factor, *cal.gyroscope.scale_factor, 0.0));

  Result<SensorCorrections> c = CorrectionsFromJson(saved, "r.json");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_TRUE(IsNear(c->accel.matrix, cal.accelerometer.correction.matrix, 0.0));
  EXPECT_TRUE(IsNear(c->gyro.offset, cal.gyroscope.correction.offset, 0.0));
}

TEST(CalibrationJsonTest, BadSavedResultsNameTheField) {
  SixPositionCalibration cal;
  ASSERT_NO_FATAL_FAILURE(Calibrated(Mode::kStandard, &cal));
  nlohmann::json j = ToJson(cal);
  const struct {
    const char* path;
    nlohmann::json value;
    const char* expected;
  } cases[] = {
      {"/accelerometer/bias", {1, 2}, "r.json: field accelerometer.bias must be an array of 3 numbers"},
      {"/gyroscope/bias", "x", "r.json: field gyroscope.bias must be an array of 3 numbers"},
      {"/recorded_at", "14 March", "r.json: field recorded_at: '14 March' is not an RFC 3339 time"},
      {"/accelerometer/correction/matrix/1", {1, "a", 3},
       "r.json: field accelerometer.correction.matrix row 2 must be an array of 3 numbers"},
  };
  for (const auto& c : cases) {
    nlohmann::json bad = j;
    bad[nlohmann::json::json_pointer(c.path)] = c.value;
    Result<RunParameters> run = RunParametersFromJson(bad, "r.json");
    Result<SensorCorrections> corr = CorrectionsFromJson(bad, "r.json");
    const std::string message = !run.ok() ? run.status().message() : corr.status().message();
    ASSERT_FALSE(run.ok() && corr.ok()) << c.path;
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
  }
  nlohmann::json missing = j;
  missing["gyroscope"].erase("bias");
  Result<RunParameters> run = RunParametersFromJson(missing, "r.json");
  ASSERT_FALSE(run.ok());
  EXPECT_EQ(run.status().message(), "r.json: field gyroscope.bias is missing");
}

}  // namespace
}  // namespace imucal
