// Schema migrations: an old database is migrated forward with its data; a newer
// one is refused; a database numbered as each engine numbered its migrations before
// the one numbering (SQLite 1-5, PostgreSQL 1-4) is renumbered and migrated on. The
// old databases are made with the sqlite3 shell and psql, as a real older imucald
// would have left them.
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "server/postgres_store.h"
#include "server/sqlite_store.h"
#include "tests/file_helpers.h"
#include "tests/server/test_store.h"

namespace imucal {
namespace {

namespace fs = std::filesystem;

class MigrationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("imucal_migration_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_ = (dir_ / "old.db").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  void Sqlite(const std::string& sql) {
    const fs::path script = dir_ / "script.sql";
    std::ofstream(script) << sql;
    ASSERT_EQ(std::system(("sqlite3 " + db_ + " < " + script.string()).c_str()), 0) << sql;
  }

  fs::path dir_;
  std::string db_;
};

TEST_F(MigrationTest, AVersionOneDatabaseIsMigratedForwardWithItsData) {
  Sqlite(testing::Slurp(std::string(IMUCAL_SOURCE_DIR) + "/migrations/sqlite/0001_runs.sql") +
         "INSERT INTO devices (serial, created_at) VALUES ('OLD1', 1.7e9);\n"
         "INSERT INTO runs (device, kind, mode, content_sha256, recorded_at, uploaded_at, status,"
         " inputs) VALUES ('OLD1', 'six_position', 'standard', 'abc', 1.7e9, 1.7e9, 'accepted',"
         " '{}');\n"
         "INSERT INTO calibrations (run_id, document) VALUES (1, '{}');\n"
         "UPDATE devices SET released_run_id = 1;\n"
         "PRAGMA user_version = 1;\n");
  Result<std::unique_ptr<SqliteStore>> store = SqliteStore::Open({db_, 1, 1000});
  ASSERT_TRUE(store.ok()) << store.status().message();
  EXPECT_TRUE((*store)->CheckReady().ok());
  Result<std::optional<StoredRun>> run = (*store)->GetRun("OLD1", 1);
  ASSERT_TRUE(run.ok() && *run) << run.status().message();
  EXPECT_EQ((*run)->content_sha256, "abc");
  // Migration 3 moved the release to the releases of its kind.
  EXPECT_TRUE((*run)->released);
  Result<std::optional<DeviceRecord>> device = (*store)->GetDevice("OLD1");
  ASSERT_TRUE(device.ok() && *device);
  EXPECT_EQ((*device)->released_runs, (std::map<std::string, std::int64_t>{{"six_position", 1}}));
  // The tables of migration 2 exist now.
  Result<std::vector<ApiKey>> keys = (*store)->ListKeys();
  ASSERT_TRUE(keys.ok()) << keys.status().message();
  EXPECT_TRUE(keys->empty());
  // And those of migration 4; the release kept its run, with no certificate (it
  // was released before certificates were numbered).
  Result<std::vector<ProfileVersion>> profiles = (*store)->ProfileVersions("device:OLD1");
  ASSERT_TRUE(profiles.ok()) << profiles.status().message();
  EXPECT_TRUE(profiles->empty());
  EXPECT_FALSE((*run)->certificate.has_value());
  // Migration 5's columns: nothing kept for a run without a certificate.
  Result<std::optional<std::string>> kept = (*store)->KeptCertificate(1, CertificateForm::kPdf);
  ASSERT_TRUE(kept.ok()) << kept.status().message();
  EXPECT_FALSE(kept->has_value());
  EXPECT_EQ(SqliteStore::SchemaVersion(), 7);
}

std::string Migration(const std::string& engine, const std::string& name) {
  return testing::Slurp(std::string(IMUCAL_SOURCE_DIR) + "/migrations/" + engine + "/" + name);
}

// What the main of 2026-12-18 left: SQLite's own numbering, five migrations (today's
// 0001-0003, 0005, 0006), user_version 5, no application id; or only the first four.
TEST_F(MigrationTest, ADatabaseOfTheEngineOwnNumberingIsRenumberedAndMigratedOn) {
  for (const bool kept_certificates : {true, false}) {
    fs::remove(db_);
    std::string sql;
    for (const char* name : {"0001_runs.sql", "0002_keys_and_audit.sql", "0003_releases_per_kind.sql",
                             "0005_profiles_and_certificates.sql"}) {
      sql += Migration("sqlite", name);
    }
    if (kept_certificates) sql += Migration("sqlite", "0006_kept_certificates.sql");
    sql += "INSERT INTO devices (serial, created_at) VALUES ('OLD2', 1.7e9);\n";
    sql += kept_certificates ? "PRAGMA user_version = 5;\n" : "PRAGMA user_version = 4;\n";
    Sqlite(sql);
    for (int open = 0; open < 2; ++open) {  // and once more, in the one numbering
      Result<std::unique_ptr<SqliteStore>> store = SqliteStore::Open({db_, 1, 1000});
      ASSERT_TRUE(store.ok()) << kept_certificates << ": " << store.status().message();
      EXPECT_TRUE((*store)->CheckReady().ok());
      Result<std::optional<DeviceRecord>> device = (*store)->GetDevice("OLD2");
      ASSERT_TRUE(device.ok() && *device) << device.status().message();
      Result<std::optional<std::string>> kept = (*store)->KeptCertificate(1, CertificateForm::kHtml);
      EXPECT_TRUE(kept.ok()) << kept.status().message();  // 0006's columns exist
    }
  }
}

// The same for PostgreSQL, whose own numbering had four (today's 0001, 0004-0006).
TEST_F(MigrationTest, APostgresDatabaseOfItsOwnNumberingIsRenumberedAndMigratedOn) {
  const std::string base = testing::TestPostgresUri();
  if (base.empty()) GTEST_SKIP() << "runs under the postgresql. prefix (IMUCAL_TEST_POSTGRES)";
  const std::string uri = testing::NewPostgresDatabase(base, "renumbered");
  const fs::path script = dir_ / "old.sql";
  std::ofstream(script) << Migration("postgresql", "0001_schema.sql")
                        << Migration("postgresql", "0004_raw_files_stored_as_they_are.sql")
                        << Migration("postgresql", "0005_profiles_and_certificates.sql")
                        << "CREATE TABLE schema_migrations (version integer NOT NULL);\n"
                           "INSERT INTO schema_migrations VALUES (3);\n"
                           "INSERT INTO devices (serial, created_at) VALUES ('OLD3', 1.7e9);\n";
  ASSERT_EQ(std::system(("PGOPTIONS='-c client_min_messages=warning' psql '" + uri +
                         "' -qX -v ON_ERROR_STOP=1 -f " + script.string() + " >/dev/null")
                            .c_str()),
            0);
  for (int open = 0; open < 2; ++open) {
    Result<std::unique_ptr<PostgresStore>> store = PostgresStore::Open({.uri = uri, .connections = 1});
    ASSERT_TRUE(store.ok()) << store.status().message();
    EXPECT_TRUE((*store)->CheckReady().ok());
    Result<std::optional<DeviceRecord>> device = (*store)->GetDevice("OLD3");
    ASSERT_TRUE(device.ok() && *device) << device.status().message();
    Result<std::optional<std::string>> kept = (*store)->KeptCertificate(1, CertificateForm::kPdf);
    EXPECT_TRUE(kept.ok()) << kept.status().message();  // 0006's column exists
  }
  EXPECT_EQ(PostgresStore::SchemaVersion(), SqliteStore::SchemaVersion());
}

TEST_F(MigrationTest, ADatabaseNewerThanTheBinaryIsRefused) {
  Sqlite("CREATE TABLE future (x);\nPRAGMA user_version = 99;\n");
  Result<std::unique_ptr<SqliteStore>> store = SqliteStore::Open({db_, 1, 1000});
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.status().message().find("the database has schema version 99, newer than this "
                                          "imucald knows (7)"),
            std::string::npos)
      << store.status().message();
}

TEST_F(MigrationTest, ANewDatabaseGetsTheWholeSchemaOnce) {
  for (int i = 0; i < 2; ++i) {
    Result<std::unique_ptr<SqliteStore>> store = SqliteStore::Open({db_, 2, 1000});
    ASSERT_TRUE(store.ok()) << store.status().message();
    EXPECT_TRUE((*store)->CheckReady().ok());
  }
}

}  // namespace
}  // namespace imucal
