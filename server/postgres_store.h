// The PostgreSQL implementation of the API's Store (libpq), for deployments of
// several imucald replicas over one database: a pool of connections, schema
// migrations applied under an advisory lock (replicas that start together migrate
// once), and a listener that hears every committed change on the channel
// imucal_changes (LISTEN/NOTIFY, from triggers), so that ChangeVersion costs no
// query and a change made through one replica empties every replica's caches.
// The one file besides postgres_store.cc that knows libpq.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "domain/store.h"
#include "server/store_copy.h"

struct pg_conn;

namespace imucal {

struct PostgresOptions {
  std::string uri;  // a libpq connection URI; the password from it, PGPASSWORD or ~/.pgpass
  int connections = 4;           // pooled connections (--db-pool)
  int connect_timeout_s = 3;     // a connection attempt gives up after this long
  // A statement running longer is cancelled by the server; with TCP keepalives and
  // a TCP user timeout, no request waits past about this long for a database that
  // stopped answering.
  int statement_timeout_ms = 10000;
};

class PostgresStore : public Store, public TableRows {
 public:
  // Connects, applies the migrations the database lacks (refusing one newer than
  // this binary) and starts listening for changes. kUnavailable when the database
  // cannot be reached, naming it without its password.
  static Result<std::unique_ptr<PostgresStore>> Open(const PostgresOptions& options);
  ~PostgresStore() override;

  static int SchemaVersion();  // the number of migrations/postgresql files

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
  Status AddKey(const ApiKey& key) override;
  Result<std::vector<ApiKey>> ListKeys() override;
  Status RevokeKey(const std::string& key_id, double now_unix_s) override;
  // A counter the listener advances on every notification; while the listener is
  // disconnected (changes could be missed), every call advances it, so that no
  // cache outlives what it cannot hear about.
  Result<std::int64_t> ChangeVersion() override;
  Status CheckReady() override;
  std::uint64_t WriteWaits() const override { return lock_waits_; }
  Result<TableCounts> Counts() override;
  // kInvalidInput: PostgreSQL is backed up with its own tools.
  Status Backup(const std::string& destination) override;

  // For copy-store: read through a cursor in one snapshot; blobs as bytea, bound
  // in binary; EndCopy moves the id sequences past the copied ids.
  Status ReadRows(const TableSpec& table, const Page& visit) override;
  Status BeginCopy() override;
  Status WriteRows(const TableSpec& table, const std::vector<Row>& rows) override;
  Status EndCopy() override;

  class Connection;  // a pooled connection, returned when it goes out of scope

 private:
  explicit PostgresStore(const PostgresOptions& options);
  Result<Connection> Acquire();
  void Return(pg_conn* conn);
  // After a write this process committed: its own later reads see it at once.
  void Changed();
  void Listen();  // the listener thread

  const PostgresOptions options_;
  std::mutex mutex_;
  std::condition_variable available_;
  std::vector<pg_conn*> idle_;
  int open_ = 0;  // connections made, idle or lent
  // After a failed connection attempt, until when new ones fail at once, and why.
  std::chrono::steady_clock::time_point retry_after_;
  std::string down_reason_;
  std::atomic<std::uint64_t> lock_waits_{0};
  std::atomic<std::int64_t> change_version_{0};
  std::atomic<bool> listening_{false};
  std::atomic<bool> stopping_{false};
  int wake_fd_ = -1;  // wakes the listener to stop
  std::thread listener_;
  std::unique_ptr<Connection> copy_;  // while a copy is written
};

}  // namespace imucal
