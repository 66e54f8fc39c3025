// The SQLite implementation of the API's Store: one database file, WAL, a small
// pool of connections, schema migrations applied at open.
#pragma once

#include <sys/types.h>

#include <array>
#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "domain/store.h"
#include "server/store_copy.h"

struct sqlite3;
struct sqlite3_stmt;

namespace imucal {

struct SqliteOptions {
  std::string path;            // the database file, created when missing
  int connections = 4;         // pooled connections (readers run concurrently under WAL)
  int busy_timeout_ms = 5000;  // how long a writer waits for another one
  // CheckReady fails while the database's file system has less free than this:
  // an upload would fail to be stored.
  std::uint64_t min_free_bytes = 16u << 20;
};

class SqliteStore : public Store, public TableRows {
 public:
  // Opens (or creates) the database and applies the migrations it lacks. Refuses a
  // database whose schema is newer than this binary's.
  static Result<std::unique_ptr<SqliteStore>> Open(const SqliteOptions& options);
  ~SqliteStore() override;

  // The schema version this binary creates (the number of migrations).
  static int SchemaVersion();

  Result<Inserted> InsertRun(const NewRun& run) override;
  Result<std::optional<StoredRun>> GetRun(const std::string& device, std::int64_t run_id) override;
  Result<std::vector<StoredRun>> ListRuns(const std::string& device, int limit,
                                          const std::optional<RunCursor>& cursor) override;
  Result<std::vector<StoredRun>> AcceptedRuns(const std::string& device,
                                              const std::string& kind) override;
  Result<std::optional<StoredRun>> LatestRun(const std::string& device,
                                             const std::string& kind) override;
  Result<std::optional<StoredRun>> ReleasedRun(const std::string& device,
                                               const std::string& kind) override;
  Result<std::optional<DeviceRecord>> GetDevice(const std::string& serial) override;
  Result<std::vector<std::string>> DeviceSerials(
      int limit, const std::optional<std::string>& after_serial) override;
  Status Release(const std::string& device, std::int64_t run_id, const std::string& actor) override;
  Result<std::int64_t> AddProfileVersion(const std::string& subject, const std::string& document_json,
                                         const std::string& actor) override;
  Result<std::vector<ProfileVersion>> ProfileVersions(const std::string& subject) override;
  Result<std::vector<StoredRun>> RunsWithoutDigest(int limit) override;
  Status SetDigest(std::int64_t run_id, const std::string& digest_json) override;
  Status Reject(const std::string& device, std::int64_t run_id, const std::string& reason,
                const std::string& actor) override;
  Result<bool> ReadRawFile(const std::string& device, std::int64_t run_id,
                           const std::string& name, const PieceSink& piece) override;
  Result<std::optional<std::string>> KeptCertificate(std::int64_t run_id,
                                                    CertificateForm form) override;
  Result<std::string> KeepCertificate(std::int64_t run_id, CertificateForm form,
                                      const std::string& document) override;
  Result<std::optional<ApiKey>> FindKey(const std::string& key_id) override;
  // PRAGMA data_version, read on one of a few connections kept for it.
  Result<std::int64_t> ChangeVersion() override;
  // That the file at the path is still the database opened, the schema version,
  // and the free space of the database's file system.
  Status CheckReady() override;
  std::uint64_t WriteWaits() const override { return busy_waits_; }

  Status AddKey(const ApiKey& key) override;
  Result<std::vector<ApiKey>> ListKeys() override;
  Status RevokeKey(const std::string& key_id, double now_unix_s) override;

  Result<TableCounts> Counts() override;

  // Writes a consistent copy of the database to the file `destination` (VACUUM
  // INTO) while the server keeps running; refuses to overwrite an existing file.
  Status Backup(const std::string& destination) override;

  // PRAGMA integrity_check: Ok, or what it found.
  Status IntegrityCheck();

  // For copy-store: reals read as %.17g and bound back as doubles, blobs as blobs.
  // The copy's transaction is BEGIN IMMEDIATE on a connection of its own.
  Status ReadRows(const TableSpec& table, const Page& visit) override;
  Status BeginCopy() override;
  Status WriteRows(const TableSpec& table, const std::vector<Row>& rows) override;
  Status EndCopy() override;

 private:
  class Connection;  // a pooled sqlite3*, returned to the pool when released
  SqliteStore(const SqliteOptions& options, std::vector<sqlite3*> connections, dev_t file_dev,
              ino_t file_ino);
  // kUnavailable when the file at options_.path is not the one opened (deleted,
  // moved or replaced while the store ran): what is written would be lost.
  Status CheckFile() const;
  // The write lock (write_mutex_), once CheckFile holds: how every write begins.
  Result<std::unique_lock<std::mutex>> LockForWrite();
  Connection Acquire();
  void Return(sqlite3* db);
  static int OnBusy(void* store, int attempt);

  // SQLite has one writer at a time; writers of this process queue here rather
  // than in SQLite's busy handler, whose polling can starve one of them under a
  // steady stream of writes (seen: 5 s waits with 8 concurrent uploaders). Taken
  // before a connection, so that queued writers leave the pool to readers.
  std::mutex write_mutex_;
  std::mutex mutex_;
  std::condition_variable available_;
  std::vector<sqlite3*> idle_;
  std::vector<sqlite3*> all_;
  const SqliteOptions options_;
  const dev_t file_dev_;  // the database file's identity when it was opened
  const ino_t file_ino_;
  std::atomic<std::uint64_t> busy_waits_{0};

  // Connections that only read PRAGMA data_version, which changes on a connection
  // when any other connection commits; change_version_ counts the changes the
  // first one sees. Several, so that concurrent requests do not queue for one
  // while nothing changes; a reader that sees a change has the first one look
  // too. So every commit before a call is counted in what it returns, and once:
  // a version passes only when the store changed (caches such as the fleet's,
  // costly to fill, are not emptied for nothing).
  struct VersionReader {
    std::mutex mutex;
    sqlite3* db = nullptr;
    sqlite3_stmt* stmt = nullptr;
    std::int64_t data_version = -1;
    Result<bool> Changed();  // whether data_version changed since the last look; mutex held
  };
  static constexpr int kVersionReaders = 4;
  std::array<VersionReader, kVersionReaders> version_readers_;
  std::atomic<std::int64_t> change_version_{0};
  std::unique_ptr<Connection> copy_;  // while a copy is written
};

}  // namespace imucal
