// The Store contract (domain/store.h), on each store (an SQLite file, or a PostgreSQL
// database: tests/server/test_store.h), with two store instances over one database
// where replicas would race: an upload is stored whole or not at all and once for
// one content, a release racing a reject never leaves a rejected run released, runs
// are never deleted, and a change through one instance is seen by the other.
#include <atomic>
#include <deque>
#include <chrono>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "http/keys.h"
#include "server/open_store.h"
#include "tests/server/test_store.h"

namespace imucal {
namespace {

using namespace std::chrono_literals;

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("imucal_store_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    db_ = testing::TestDb(dir_);
    ASSERT_NO_FATAL_FAILURE(Open(&a_));
    ASSERT_NO_FATAL_FAILURE(Open(&b_));
  }
  void TearDown() override {
    a_.reset();
    b_.reset();
    std::filesystem::remove_all(dir_);
  }

  // Another instance over the same database, as a second replica has.
  void Open(std::unique_ptr<Store>* store) {
    Result<std::unique_ptr<Store>> s = OpenStore(db_, {.connections = 4});
    ASSERT_TRUE(s.ok()) << s.status().message();
    *store = std::move(s.value());
  }

  // A run of `device` whose content is `content`, with two raw files.
  NewRun Run(const std::string& device, const std::string& content) {
    files_.push_back(content + " file one");
    files_.push_back(content + " file two");
    NewRun run;
    run.device = device;
    run.kind = "six_position";
    run.mode = "standard";
    run.content_sha256 = Sha256Hex(content);
    run.recorded_at_unix_s = 1.7e9 + static_cast<double>(files_.size());
    run.uploaded_at_unix_s = 1.7e9;
    run.inputs_json = R"({"options": {}})";
    run.calibration_json = R"({"kind": "six_position"})";
    run.positions = {{0, "a.txt", "+x", 100, "{}"}, {1, "b.txt", "-x", 100, "{}"}};
    for (std::size_t i = files_.size() - 2; i < files_.size(); ++i) {
      run.raw_files.push_back({"file" + std::to_string(i) + ".txt", files_[i], Sha256Hex(files_[i])});
    }
    run.actor = "test";
    return run;
  }

  std::filesystem::path dir_;
  std::string db_;
  std::unique_ptr<Store> a_, b_;
  std::deque<std::string> files_;  // raw file contents, which must outlive InsertRun
};

TEST_F(StoreTest, AnUploadIsStoredWholeWithItsFiles) {
  const NewRun run = Run("DEV1", "content 1");
  Result<Store::Inserted> inserted = a_->InsertRun(run);
  ASSERT_TRUE(inserted.ok()) << inserted.status().message();
  EXPECT_TRUE(inserted->created);
  Result<TableCounts> counts = b_->Counts();
  ASSERT_TRUE(counts.ok()) << counts.status().message();
  EXPECT_EQ(counts->devices, 1);
  EXPECT_EQ(counts->runs, 1);
  EXPECT_EQ(counts->calibrations, 1);
  EXPECT_EQ(counts->positions, 2);
  EXPECT_EQ(counts->raw_files, 2);
  EXPECT_EQ(counts->audit, 1);
  Result<std::optional<std::string>> file =
      testing::StoredFile(*b_, "DEV1", inserted->run.run_id, run.raw_files[1].name);
  ASSERT_TRUE(file.ok()) << file.status().message();
  ASSERT_TRUE(file->has_value());
  EXPECT_EQ(**file, run.raw_files[1].content);
  Result<std::optional<StoredRun>> back = b_->GetRun("DEV1", inserted->run.run_id);
  ASSERT_TRUE(back.ok() && back->has_value());
  EXPECT_EQ((*back)->recorded_at_unix_s, run.recorded_at_unix_s);  // exactly
  EXPECT_EQ((*back)->content_sha256, run.content_sha256);
}

// A recording stored in several parts (about 3 MB compressed) is read back in
// pieces of at most 256 KiB that join to what was uploaded.
TEST_F(StoreTest, ALargeFileIsReadBackInPiecesAsItWasUploaded) {
  NewRun run = Run("DEV1", "large");
  std::mt19937_64 rng(7);
  std::string& big = files_.emplace_back();
  while (big.size() < (6u << 20)) {
    const std::uint64_t v = rng();
    big += std::to_string(v % 1000003) + "\t" + std::to_string(v >> 40) + "\n";
  }
  run.raw_files[0] = {"big.txt", big, Sha256Hex(big)};
  Result<Store::Inserted> inserted = a_->InsertRun(run);
  ASSERT_TRUE(inserted.ok()) << inserted.status().message();
  Result<std::optional<std::string>> back =
      testing::StoredFile(*b_, "DEV1", inserted->run.run_id, "big.txt");
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_TRUE(back->has_value());
  EXPECT_TRUE(**back == big) << "read back " << (*back)->size() << " bytes of " << big.size();
  Result<std::optional<std::string>> none =
      testing::StoredFile(*b_, "DEV1", inserted->run.run_id, "other.txt");
  ASSERT_TRUE(none.ok()) << none.status().message();
  EXPECT_FALSE(none->has_value());
}

TEST_F(StoreTest, TheSameContentIsStoredOnceWhenWritersRaceForIt) {
  const NewRun run = Run("DEV1", "raced content");
  constexpr int kWriters = 8;
  std::vector<Result<Store::Inserted>> results(kWriters, Status::Internal("not run"));
  std::vector<std::thread> writers;
  std::atomic<bool> go{false};
  for (int i = 0; i < kWriters; ++i) {
    writers.emplace_back([&, i] {
      while (!go) std::this_thread::yield();
      results[i] = (i % 2 ? a_ : b_)->InsertRun(run);  // two "replicas"
    });
  }
  go = true;
  for (std::thread& t : writers) t.join();
  int created = 0;
  for (const auto& r : results) {
    ASSERT_TRUE(r.ok()) << r.status().message();
    created += r->created;
    EXPECT_EQ(r->run.run_id, results[0]->run.run_id);
  }
  EXPECT_EQ(created, 1);
  EXPECT_EQ(a_->Counts()->runs, 1);
  EXPECT_EQ(a_->Counts()->raw_files, 2);
}

TEST_F(StoreTest, AReleaseRacingARejectNeverLeavesARejectedRunReleased) {
  for (int round = 0; round < 20; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    Result<Store::Inserted> run = a_->InsertRun(Run("DEV1", "run " + std::to_string(round)));
    ASSERT_TRUE(run.ok()) << run.status().message();
    const std::int64_t id = run->run.run_id;
    Status released, rejected;
    std::thread release([&] { released = a_->Release("DEV1", id, "admin1"); });
    std::thread reject([&] { rejected = b_->Reject("DEV1", id, "drifted", "admin2"); });
    release.join();
    reject.join();
    ASSERT_TRUE(rejected.ok()) << rejected.message();
    // Either the release came first (and the reject withdrew it) or it came second
    // and was refused: never a rejected run that is released.
    EXPECT_TRUE(released.ok() || released.code() == StatusCode::kConflict) << released.message();
    Result<std::optional<StoredRun>> after = b_->GetRun("DEV1", id);
    ASSERT_TRUE(after.ok() && after->has_value());
    EXPECT_FALSE((*after)->accepted);
    EXPECT_FALSE((*after)->released) << "a rejected run is released";
    Result<std::optional<DeviceRecord>> device = a_->GetDevice("DEV1");
    ASSERT_TRUE(device.ok() && device->has_value());
    EXPECT_EQ((*device)->released_runs.count("six_position"), 0u);
  }
}

TEST_F(StoreTest, RunsAreNeverDeletedOnlyMarked) {
  Result<Store::Inserted> first = a_->InsertRun(Run("DEV1", "one"));
  Result<Store::Inserted> second = a_->InsertRun(Run("DEV1", "two"));
  ASSERT_TRUE(first.ok() && second.ok());
  ASSERT_TRUE(a_->Release("DEV1", second->run.run_id, "admin").ok());
  ASSERT_TRUE(a_->Reject("DEV1", second->run.run_id, "bad fixture", "admin").ok());
  EXPECT_EQ(a_->Reject("DEV1", second->run.run_id, "again", "admin").code(), StatusCode::kConflict);
  EXPECT_EQ(a_->Release("DEV1", second->run.run_id, "admin").code(), StatusCode::kConflict);
  EXPECT_EQ(a_->Release("DEV1", 999999, "admin").code(), StatusCode::kNotFound);
  Result<std::vector<StoredRun>> runs = b_->ListRuns("DEV1", 10, std::nullopt);
  ASSERT_TRUE(runs.ok());
  ASSERT_EQ(runs->size(), 2u);
  EXPECT_EQ(runs->front().reject_reason, "bad fixture");
  Result<std::optional<StoredRun>> current = b_->CurrentRun("DEV1", "six_position");
  ASSERT_TRUE(current.ok() && current->has_value());
  EXPECT_EQ((*current)->run_id, first->run.run_id);
  EXPECT_EQ(b_->Counts()->audit, 4);  // two uploads, a release, a reject
}

// What lets a lookup be answered from memory: while nothing changes, the version
// stays (on PostgreSQL, once the listener is connected; until then it moves on
// every call, so that nothing is cached that a missed change would make stale).
TEST_F(StoreTest, TheChangeVersionStaysWhileNothingChanges) {
  std::int64_t last = *a_->ChangeVersion(), same = 0;
  for (int i = 0; i < 1000 && same < 20; ++i) {
    std::this_thread::sleep_for(1ms);
    const std::int64_t v = *a_->ChangeVersion();
    same = v == last ? same + 1 : 0;
    last = v;
  }
  EXPECT_EQ(same, 20) << "the version kept moving with nothing changed";
}

TEST_F(StoreTest, AChangeThroughOneInstanceReachesTheOtherAndKeysAreAdministered) {
  Result<std::int64_t> before = b_->ChangeVersion();
  ASSERT_TRUE(before.ok()) << before.status().message();
  Result<GeneratedKey> key = GenerateKey(Scope::kRead, "fleet", 1.7e9);
  ASSERT_TRUE(key.ok());
  ASSERT_TRUE(a_->AddKey(key->record).ok());
  EXPECT_EQ(a_->AddKey(key->record).code(), StatusCode::kConflict);
  // Seen within 100 ms: a bound that detects a lost notification, not a measure
  // (bench/replicas.sh measures how long a change takes).
  std::int64_t now = *before;
  for (int i = 0; i < 100 && now == *before; ++i) {
    std::this_thread::sleep_for(1ms);
    now = *b_->ChangeVersion();
  }
  EXPECT_GT(now, *before);
  Result<std::optional<ApiKey>> found = b_->FindKey(key->record.key_id);
  ASSERT_TRUE(found.ok() && found->has_value());
  EXPECT_EQ((*found)->scope, Scope::kRead);
  ASSERT_TRUE(b_->RevokeKey(key->record.key_id, 1.8e9).ok());
  EXPECT_EQ(b_->RevokeKey(key->record.key_id, 1.8e9).code(), StatusCode::kNotFound);
  EXPECT_TRUE((*a_->FindKey(key->record.key_id))->revoked_at_unix_s.has_value());
  Result<std::vector<ApiKey>> keys = a_->ListKeys();
  ASSERT_TRUE(keys.ok());
  EXPECT_EQ(keys->size(), 1u);
}

// A newer imucald migrated the database (its schema version set as a migration
// would, with the engine's own shell): a running instance is no longer ready, and
// a new one is refused, saying why.
TEST_F(StoreTest, ADatabaseANewerImucaldMigratedIsRefused) {
  ASSERT_TRUE(a_->CheckReady().ok());
  const std::string command =
      testing::TestPostgresUri().empty()
          ? "sqlite3 '" + db_ + "' 'PRAGMA user_version = 99'"
          : "psql '" + db_ + "' -qX -v ON_ERROR_STOP=1 -c 'UPDATE schema_migrations SET version = 99' >/dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const Status ready = a_->CheckReady();
  EXPECT_EQ(ready.code(), StatusCode::kUnavailable) << ready.message();
  Result<std::unique_ptr<Store>> newer = OpenStore(db_, {});
  ASSERT_FALSE(newer.ok());
  EXPECT_NE(newer.status().message().find("schema version 99, newer than this imucald"), std::string::npos)
      << newer.status().message();
}

}  // namespace
}  // namespace imucal
