// `imucald copy-store`: SQLite to the test's store (PostgreSQL when the suite runs
// as postgresql.*, else another SQLite file) and back to SQLite gives a store that
// answers every read exactly as the original did, with the same keys, and that
// goes on numbering runs after the copied ones. A destination that holds anything
// is refused and left as it was.
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::SimulatedRunFiles;

// Exit status and stderr of `imucald copy-store --from from --to to`.
std::pair<int, std::string> RunCopyStore(const std::string& from, const std::string& to) {
  const std::string command =
      std::string(IMUCALD) + " copy-store --from '" + from + "' --to '" + to + "' 2>&1";
  std::FILE* pipe = ::popen(command.c_str(), "r");
  std::string output;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) output.append(buf, n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

class CopyStoreTest : public testing::ServiceTest {
 protected:
  // The status and body of every read a client can make, by path: the device
  // list, and per device its record, runs, each run, its raw files' samples, the
  // lookup in every export format (a 422 where the device lacks what the format
  // needs), and the drift.
  std::map<std::string, std::string> Everything() {
    std::map<std::string, std::string> bodies;
    const auto get = [&](const std::string& path) {
      httplib::Result r = Get(path, reader_);
      EXPECT_TRUE(r) << path;
      if (!r) return nlohmann::json();
      nlohmann::json body = nlohmann::json::parse(r->body, nullptr, false);
      // A problem's request_id names the request, not what is stored.
      const bool problem = r->get_header_value("Content-Type") == "application/problem+json";
      if (problem) body.erase("request_id");
      bodies[path] = std::to_string(r->status) + " " + (problem ? body.dump() : r->body);
      return body;
    };
    const nlohmann::json devices = get("/v1/devices");
    for (const nlohmann::json& device : devices["devices"]) {
      const std::string base = "/v1/devices/" + device["serial"].get<std::string>();
      get(base);
      get(base + "/drift");
      for (const char* format : {"json", "px4", "ardupilot", "kalibr", "csv"}) {
        get(base + "/calibration?format=" + format);
      }
      const nlohmann::json runs = get(base + "/runs");
      for (const nlohmann::json& run : runs["runs"]) {
        const std::string path = base + "/runs/" + run["run_id"].get<std::string>();
        get(path);
        for (int i = 0; i < 6; ++i) get(path + "/samples?file=pose" + std::to_string(i) + ".txt");
      }
    }
    return bodies;
  }
};

TEST_F(CopyStoreTest, ARoundTripThroughTheOtherEngineServesTheSameAndNumbersOn) {
  const std::string source = (dir_ / "source.db").string();
  const std::string middle = db_path_;  // PostgreSQL under postgresql.*
  const std::string back = (dir_ / "back.db").string();
  db_path_ = source;
  StartService();
  for (int seed = 1; seed <= 3; ++seed) {
    ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(seed),
                     {{"recorded_at", "2024-01-0" + std::to_string(seed) + "T08:00:00Z"},
                      {"operator", "anna"}, {"notes", "run " + std::to_string(seed)}})
                  ->status,
              201);
  }
  ASSERT_EQ(Upload("SIM00002", SimulatedRunFiles(9, "SIM00002"), {})->status, 201);
  ASSERT_EQ(PostJson("/v1/devices/SIM00001/runs/1/release", "", admin_)->status, 200);
  ASSERT_EQ(PostJson("/v1/devices/SIM00001/runs/2/reject", R"({"reason": "loose mount"})", admin_)
                ->status,
            200);
  const std::map<std::string, std::string> original = Everything();
  ASSERT_EQ(original.size(), 1 + 2 * 8 + 4 * 7u);  // the list; 8 per device; 7 per run
  EXPECT_EQ(original.at("/v1/devices/SIM00001/runs/3/samples?file=pose5.txt").substr(0, 4), "200 ");
  const Result<TableCounts> counts = store_->Counts();
  ASSERT_TRUE(counts.ok());
  StopService();

  for (const auto& [from, to] : {std::pair{source, middle}, std::pair{middle, back}}) {
    const auto [code, output] = RunCopyStore(from, to);
    ASSERT_EQ(code, 0) << output;
    EXPECT_NE(output.find("verified: 4 runs"), std::string::npos) << output;
  }
  for (const std::string& copy : {middle, back}) {
    db_path_ = copy;
    StartService();  // the source's keys: reader_ authenticates against the copy
    EXPECT_EQ(Everything(), original) << copy;
    const Result<TableCounts> copied = store_->Counts();
    ASSERT_TRUE(copied.ok());
    EXPECT_EQ(copied->audit, counts->audit);
    EXPECT_EQ(copied->api_keys, counts->api_keys);
    EXPECT_EQ(copied->releases, counts->releases);
    // New runs are numbered after the copied ones.
    httplib::Result next = Upload("SIM00002", SimulatedRunFiles(10, "SIM00002"), {});
    ASSERT_EQ(next->status, 201) << next->body;
    EXPECT_EQ(Json(next)["run_id"], "5");
    StopService();
  }
}

TEST_F(CopyStoreTest, ADestinationThatHoldsAnythingIsRefusedAndLeftAsItWas) {
  const std::string source = (dir_ / "source.db").string();
  const std::string destination = db_path_;
  db_path_ = source;
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1), {})->status, 201);
  StopService();
  db_path_ = destination;
  admin_.clear();
  StartService();  // adds three keys of its own
  ASSERT_EQ(Upload("SIM00003", SimulatedRunFiles(3, "SIM00003"), {})->status, 201);
  const std::map<std::string, std::string> before = Everything();
  StopService();

  const auto [code, output] = RunCopyStore(source, destination);
  EXPECT_EQ(code, 1);
  EXPECT_NE(output.find("is not empty (1 runs, 3 keys)"), std::string::npos) << output;
  StartService();
  EXPECT_EQ(Everything(), before);
}

TEST_F(CopyStoreTest, ASourceThatCannotBeOpenedIsNamed) {
  const auto [code, output] = RunCopyStore((dir_ / "missing" / "x.db").string(), db_path_);
  EXPECT_EQ(code, 1);
  EXPECT_NE(output.find("--from"), std::string::npos) << output;
  EXPECT_NE(output.find("missing/x.db"), std::string::npos) << output;
}

}  // namespace
}  // namespace imucal
