// Bad requests: each gets its 4xx and a problem document whose detail says what
// was wrong and where, and nothing is stored.
#include <cstdint>
#include <functional>

#include <gtest/gtest.h>

#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::RunFiles;
using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;

// A run whose file `index` is replaced by `content`.
RunFiles WithFile(RunFiles run, std::size_t index, std::string content) {
  run.files[index].second = std::move(content);
  return run;
}

// The text with field `field` (0-based, tab-delimited) of data rows `first_row`
// onwards (1-based, counted from the first data row) set to `value`.
std::string SetField(const std::string& text, std::size_t first_row, int field,
                     const std::string& value, std::size_t last_row = SIZE_MAX) {
  constexpr std::size_t kHeaderLines = 13;  // the 12-line header and the column names
  std::string out;
  std::size_t line = 0, start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    std::string row = text.substr(start, end - start);
    ++line;
    if (line > kHeaderLines && line - kHeaderLines >= first_row && line - kHeaderLines <= last_row) {
      std::size_t a = 0;
      for (int f = 0; f < field; ++f) a = row.find('\t', a) + 1;
      const std::size_t b = row.find('\t', a);
      row = row.substr(0, a) + value + row.substr(b);
    }
    out += row + "\n";
    start = end + 1;
  }
  return out;
}

TEST_F(ServiceTest, BadRequestsGetTheirStatusAndADetailAndStoreNothing) {
  config_.max_upload_mb = 2;
  StartService();
  const RunFiles good = SimulatedRunFiles(1);
  httplib::Result stored = Upload("SIM00001", good, {{"recorded_at", "2024-01-01T00:00:00Z"}});
  ASSERT_EQ(stored->status, 201) << stored->body;
  const std::string run = "/v1/devices/SIM00001/runs/" + Json(stored)["run_id"].get<std::string>();
  const std::int64_t runs = StoredRuns();

  RunFiles five = good;
  five.files.pop_back();
  RunFiles twice = good;  // the +x pose's file, again under the -x pose's name
  twice.files[1].second = twice.files[0].second;
  RunFiles same_name = good;
  same_name.files[1].first = same_name.files[0].first;
  RunFiles big = good;
  big.files[0].second += std::string(3u << 20, '#');
  const RunFiles other_device = SimulatedRunFiles(2, "OTHER001");
  std::string truncated = good.files[2].second;
  truncated.resize(truncated.size() - 40);

  struct Case {
    const char* name;
    std::function<httplib::Result()> request;
    int status;
    std::string detail;
  };
  const std::vector<Case> cases = {
      {"wrong content type",
       [&] { return Client().Post("/v1/devices/SIM00001/runs", Auth(writer_), "x", "text/plain"); },
       415, "Content-Type 'text/plain' is not accepted"},
      {"no files", [&] { return Upload("SIM00001", RunFiles{}, {{"mode", "seed"}}); }, 400,
       "no recordings: send one part with a filename per recording"},
      {"five files", [&] { return Upload("SIM00001", five); }, 422,
       "a six-position test needs six recordings, one per axis up and one per axis down; got 5"},
      {"a garbage file",
       [&] { return Upload("SIM00001", WithFile(good, 3, "\x7f" "ELF\x01\x02 binary junk\n")); },
       422, "pose3.txt:1: no column for Acc_X"},
      {"text in a number field",
       [&] { return Upload("SIM00001", WithFile(good, 4, SetField(good.files[4].second, 1, 2, "abc", 1))); },
       422, "column 'Acc_X': 'abc' is not a finite number"},
      {"invalid UTF-8 garbage",
       [&] { return Upload("SIM00001", WithFile(good, 5, "\xff\xfe\x00garbage\n\xc3\x28\n")); },
       422, "pose5.txt:1: no column for Acc_X"},
      {"a truncated row", [&] { return Upload("SIM00001", WithFile(good, 2, truncated)); }, 422,
       "(a truncated row?)"},
      {"a moving IMU",
       [&] {
         // The +z pose tips halfway through: x picks up 3 m/s².
         return Upload("SIM00001", WithFile(good, 4, SetField(good.files[4].second, 1001, 2, "3.0")));
       },
       422, "pose4.txt: the IMU moved"},
      {"a pose twice", [&] { return Upload("SIM00001", twice); }, 422, "is up in both"},
      {"two files with one name", [&] { return Upload("SIM00001", same_name); }, 400,
       "two recordings are named 'pose0.txt'"},
      {"bad serial", [&] { return Upload("bad%20serial!", good); }, 400,
       "device serial 'bad serial!' is not valid"},
      {"overlong serial", [&] { return Upload(std::string(65, 'a'), good); }, 400,
       "use 1 to 64 letters"},
      {"serial mismatch", [&] { return Upload("SIM00001", other_device); }, 422,
       "the recordings' DeviceId OTHER001 is not the device in the path, SIM00001"},
      {"latitude out of range", [&] { return Upload("SIM00001", good, {{"latitude_deg", "95"}}); },
       422, "field latitude_deg: 95 is outside -90 to 90"},
      {"latitude not a number",
       [&] { return Upload("SIM00001", good, {{"latitude_deg", "north"}}); }, 400,
       "field latitude_deg: 'north' is not a number"},
      {"unknown field", [&] { return Upload("SIM00001", good, {{"lattitude_deg", "52"}}); }, 400,
       "part 'lattitude_deg' is neither a recording"},
      {"unknown mode", [&] { return Upload("SIM00001", good, {{"mode", "fast"}}); }, 400,
       "field mode: 'fast' is not one of standard, seed"},
      {"unsupported kind", [&] { return Upload("SIM00001", good, {{"kind", "magnetometer"}}); },
       400, "field kind: 'magnetometer' is not one of six_position, allan"},
      {"bad recorded_at", [&] { return Upload("SIM00001", good, {{"recorded_at", "yesterday"}}); },
       400, "field recorded_at: 'yesterday' is not an RFC 3339 time"},
      {"wrong accelerometer unit", [&] { return Upload("SIM00001", good, {{"accel_unit", "g"}}); },
       422, "the readings look like m/s2: set accel_unit=m/s2"},
      {"seed mode with a gravity",
       [&] { return Upload("SIM00001", good, {{"mode", "seed"}, {"gravity_m_s2", "9.81"}}); }, 422,
       "field gravity_m_s2 cannot be used with mode seed"},
      {"bad JSON", [&] { return PostJson("/v1/devices/SIM00001/runs", "{\"positions\": [", writer_); },
       400, "the body is not valid JSON"},
      {"JSON pose without a mean",
       [&] {
         return PostJson("/v1/devices/SIM00001/runs",
                         R"({"positions": [{"gyro_mean": [0, 0, 0]}]})", writer_);
       },
       400, "field positions[0].accel_mean is missing"},
      {"oversized upload", [&] { return Upload("SIM00001", big); }, 413,
       "larger than the limit of 2 MB"},
      {"unknown run", [&] { return Get("/v1/devices/SIM00001/runs/999", reader_); }, 404,
       "device SIM00001 has no run '999'"},
      {"run id not a number", [&] { return Get("/v1/devices/SIM00001/runs/abc", reader_); }, 404,
       "has no run 'abc'"},
      {"unknown device", [&] { return Get("/v1/devices/NOPE/calibration", reader_); }, 404,
       "device NOPE has no accepted run that calibrates its accelerometer (six_position or "
       "multi_position)"},
      {"release an unknown run",
       [&] { return PostJson("/v1/devices/SIM00001/runs/999/release", "", admin_); }, 404,
       "device SIM00001 has no run '999'"},
      {"reject without a reason", [&] { return PostJson(run + "/reject", "{}", admin_); }, 400,
       "a reject needs a JSON body {\"reason\": \"...\"}"},
      {"bad limit", [&] { return Get("/v1/devices/SIM00001/runs?limit=0", reader_); }, 400,
       "query parameter limit: '0' must be a whole number from 1 to 100"},
      {"bad cursor", [&] { return Get("/v1/devices/SIM00001/runs?cursor=xyz", reader_); }, 400,
       "query parameter cursor: 'xyz' is not a cursor this server returned"},
      {"unknown path", [&] { return Get("/v2/devices", reader_); }, 404,
       "no such resource: GET /v2/devices"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    httplib::Result r = c.request();
    ASSERT_TRUE(r) << "no response";
    EXPECT_EQ(r->status, c.status) << r->body;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json");
    const nlohmann::json problem = Json(r);
    ASSERT_TRUE(problem.is_object()) << r->body;
    EXPECT_EQ(problem["status"], c.status);
    EXPECT_NE(problem["detail"].get<std::string>().find(c.detail), std::string::npos)
        << "detail: " << problem["detail"];
    EXPECT_EQ(StoredRuns(), runs);
  }
  // A rejected run cannot be released.
  ASSERT_EQ(PostJson(run + "/reject", R"({"reason": "test"})", admin_)->status, 200);
  httplib::Result conflict = PostJson(run + "/release", "", admin_);
  EXPECT_EQ(conflict->status, 409);
  EXPECT_NE(Json(conflict)["detail"].get<std::string>().find("a rejected run cannot be released"),
            std::string::npos);
  // Nothing left half-written by any of the above.
  Result<TableCounts> counts = service_->store().Counts();
  EXPECT_EQ(counts->calibrations, runs);
  EXPECT_EQ(counts->positions, 6 * runs);
  EXPECT_EQ(counts->raw_files, 6 * runs);
}

}  // namespace
}  // namespace imucal
