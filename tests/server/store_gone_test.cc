// A database taken from under a running server: the SQLite file moved, deleted or
// replaced, the PostgreSQL database dropped. The server stops being ready and
// refuses writes with 503, instead of acknowledging what it cannot keep.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;
using imucal::testing::TestPostgresUri;
namespace fs = std::filesystem;

class StoreGoneTest : public ServiceTest {
 protected:
  // An upload refused with 503 and a detail holding `why`, storing nothing.
  void ExpectUploadRefused(std::uint64_t seed, const std::string& why) {
    httplib::Result r = Upload("SIM00001", SimulatedRunFiles(seed));
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 503) << r->body;
    EXPECT_EQ(r->get_header_value("Retry-After"), "1");
    EXPECT_NE(Json(r)["detail"].get<std::string>().find(why), std::string::npos) << r->body;
  }
};

TEST_F(StoreGoneTest, AMovedOrReplacedSqliteFileIsNotReadyAndRefusesWrites) {
  if (!TestPostgresUri().empty()) GTEST_SKIP() << "an SQLite file";
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1))->status, 201);
  ASSERT_EQ(ReadyzBecomes(200), 200);
  const std::string moved = db_path_ + ".moved";
  fs::rename(db_path_, moved);
  ExpectUploadRefused(2, "the database file is gone");
  EXPECT_EQ(ReadyzBecomes(503), 503);
  EXPECT_EQ(PostJson("/v1/models/MTi-630/profile", R"({"calibration_interval_days": 365})",
                     admin_)->status,
            503);
  // Put back, it is the same file: ready again, and nothing was lost.
  fs::rename(moved, db_path_);
  EXPECT_EQ(ReadyzBecomes(200), 200);
  EXPECT_EQ(StoredRuns(), 1);
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(3))->status, 201);
  // Another file at its path (a restore copied over a running server's database).
  fs::copy_file(db_path_, db_path_ + ".copy");
  fs::rename(db_path_ + ".copy", db_path_);
  ExpectUploadRefused(4, "another file took the database file's place");
  EXPECT_EQ(ReadyzBecomes(503), 503);
}

TEST_F(StoreGoneTest, ADroppedPostgresDatabaseIsNotReadyAndRefusesWrites) {
  const std::string base = TestPostgresUri();
  if (base.empty()) GTEST_SKIP() << "a PostgreSQL database";
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1))->status, 201);
  ASSERT_EQ(ReadyzBecomes(200), 200);
  const std::string name = db_path_.substr(db_path_.rfind('/') + 1);
  const std::string drop = "PGOPTIONS='-c client_min_messages=warning' psql '" + base +
                           "/postgres' -qX -v ON_ERROR_STOP=1 -c 'DROP DATABASE " + name +
                           " WITH (FORCE)' >/dev/null";
  ASSERT_EQ(std::system(drop.c_str()), 0) << drop;
  ExpectUploadRefused(2, "the database is unavailable");
  EXPECT_EQ(ReadyzBecomes(503), 503);
}

}  // namespace
}  // namespace imucal
