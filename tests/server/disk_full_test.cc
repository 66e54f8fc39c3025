// A full disk, for real: the database on a small tmpfs that a filler fills. Uploads
// answer 503 with Retry-After and store nothing, /readyz says not ready, and both
// recover once there is room again. Needs root (mount); skipped otherwise.
#include <sys/mount.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::ServiceTest;
using imucal::testing::TestPostgresUri;
using imucal::testing::SimulatedRunFiles;
using namespace std::chrono_literals;

class DiskFullTest : public ServiceTest {
 protected:
  void SetUp() override {
    ServiceTest::SetUp();
    if (!TestPostgresUri().empty()) GTEST_SKIP() << "the disk of an SQLite store: not PostgreSQL's";
    disk_ = dir_ / "disk";
    std::filesystem::create_directories(disk_);
    if (::mount("tmpfs", disk_.c_str(), "tmpfs", 0, "size=40m") != 0) {
      GTEST_SKIP() << "cannot mount a tmpfs at " << disk_ << " (not root?): " << std::strerror(errno);
    }
    mounted_ = true;
    db_path_ = (disk_ / "imucal.db").string();
  }
  void TearDown() override {
    StopService();
    if (mounted_) ::umount2(disk_.c_str(), MNT_DETACH);
    ServiceTest::TearDown();
  }

  // Writes until the file system is full.
  void Fill() {
    std::ofstream filler(disk_ / "filler", std::ios::binary);
    const std::string block(1 << 16, 'x');
    while (filler.write(block.data(), block.size())) filler.flush();
  }

  std::filesystem::path disk_;
  bool mounted_ = false;
};

TEST_F(DiskFullTest, UploadsAnswer503AndReadyzSaysNotReadyUntilThereIsRoom) {
  StartService();
  EXPECT_EQ(ReadyzBecomes(200), 200);
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1))->status, 201);
  const std::int64_t runs = StoredRuns();
  Fill();
  httplib::Result r = Upload("SIM00001", SimulatedRunFiles(2));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 503) << r->body;
  EXPECT_EQ(r->get_header_value("Retry-After"), "1");
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json");
  EXPECT_EQ(StoredRuns(), runs);
  EXPECT_EQ(ReadyzBecomes(503), 503);
  EXPECT_EQ(Get("/v1/devices/SIM00001/calibration", reader_)->status, 200) << "reads still work";

  std::filesystem::remove(disk_ / "filler");
  EXPECT_EQ(ReadyzBecomes(200), 200);
  EXPECT_EQ(Upload("SIM00001", SimulatedRunFiles(2))->status, 201);
  EXPECT_EQ(StoredRuns(), runs + 1);
}

}  // namespace
}  // namespace imucal
