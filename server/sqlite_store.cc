// SQLite store: the only file that speaks to sqlite3.
#include "server/sqlite_store.h"

#include <sqlite3.h>

#include <sys/stat.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>

#include "core/messages.h"
#include "domain/rfc3339.h"
#include "server/embedded.h"
#include "server/raw_file_codec.h"
#include "server/run_query.h"

namespace imucal {
namespace {

constexpr std::string_view kDiskFull = "the database's disk is full";

// A full disk or a writer that waited past the busy timeout may pass: kUnavailable
// (503 with Retry-After); anything else is a fault.
// `what` failed, for `message` (SQLite's): "could not WHAT: MESSAGE".
Status SqlStatus(int code, const std::string& what, const std::string& message) {
  switch (code & 0xff) {
    case SQLITE_FULL: return Status::Unavailable(std::string(kDiskFull) + " (" + what + ": " + message + ")");
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return Status::Unavailable("the database is busy with other writers (" + what + "): " + message);
    default: break;
  }
  return Status::Internal("sqlite: could not " + what + ": " + message);
}

Status SqlError(sqlite3* db, const std::string& what) {
  return SqlStatus(sqlite3_errcode(db), what, sqlite3_errmsg(db));
}

// A prepared statement with positional binding (1-based) and column reads (0-based).
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) : db_(db) {
    prepared_ = sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) == SQLITE_OK;
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& Bind(int i, double v) { return Check(sqlite3_bind_double(stmt_, i, v)); }
  Statement& Bind(int i, std::int64_t v) { return Check(sqlite3_bind_int64(stmt_, i, v)); }
  Statement& Bind(int i, const std::string& v) {
    return Check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()),
                                   SQLITE_TRANSIENT));
  }
  Statement& Bind(int i, const std::optional<std::int64_t>& v) {
    return v ? Bind(i, *v) : Check(sqlite3_bind_null(stmt_, i));
  }
  Statement& Bind(int i, const std::optional<std::string>& v) {
    return v ? Bind(i, *v) : Check(sqlite3_bind_null(stmt_, i));
  }
  // Not copied: `v` must outlive the statement's Step.
  Statement& BindBlob(int i, const std::string& v) {
    return Check(sqlite3_bind_blob(stmt_, i, v.data(), static_cast<int>(v.size()),
                                   SQLITE_STATIC));
  }

  // SQLITE_ROW or SQLITE_DONE; anything else is an error, reported by status().
  int Step() {
    if (!prepared_ || !bound_) return SQLITE_ERROR;
    return sqlite3_step(stmt_);
  }
  Status status(const std::string& what) const { return SqlError(db_, what); }

  bool IsNull(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }
  double Double(int c) const { return sqlite3_column_double(stmt_, c); }
  std::int64_t Int(int c) const { return sqlite3_column_int64(stmt_, c); }
  std::string Blob(int c) const {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt_, c));
    return p ? std::string(p, sqlite3_column_bytes(stmt_, c)) : std::string();
  }
  std::string Text(int c) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, c));
    return p ? std::string(p, sqlite3_column_bytes(stmt_, c)) : std::string();
  }

 private:
  Statement& Check(int rc) {
    bound_ = bound_ && rc == SQLITE_OK;
    return *this;
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  bool prepared_ = false;
  bool bound_ = true;
};

Status Exec(sqlite3* db, const char* sql) {
  char* error = nullptr;
  if (const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &error); rc != SQLITE_OK) {
    const std::string message = error ? error : sqlite3_errmsg(db);
    sqlite3_free(error);
    return SqlStatus(rc, "run " + text::Quote(sql), message);
  }
  return Status::Ok();
}

// BEGIN IMMEDIATE ... COMMIT, rolled back unless Commit() succeeds.
class WriteTransaction {
 public:
  explicit WriteTransaction(sqlite3* db) : db_(db), begun_(Exec(db, "BEGIN IMMEDIATE")) {}
  ~WriteTransaction() {
    if (begun_.ok() && !committed_) (void)Exec(db_, "ROLLBACK");
  }
  const Status& begun() const { return begun_; }
  Status Commit() {
    Status s = Exec(db_, "COMMIT");
    committed_ = s.ok();
    return s;
  }

 private:
  sqlite3* db_;
  Status begun_;
  bool committed_ = false;
};

StoredRun ReadRun(const Statement& s) {
  StoredRun r;
  r.run_id = s.Int(0);
  r.device = s.Text(1);
  r.kind = s.Text(2);
  r.mode = s.Text(3);
  r.content_sha256 = s.Text(4);
  r.recorded_at_unix_s = s.Double(5);
  r.uploaded_at_unix_s = s.Double(6);
  r.accepted = s.Text(7) == "accepted";
  if (!s.IsNull(8)) r.reject_reason = s.Text(8);
  r.operator_name = s.Text(9);
  r.rig = s.Text(10);
  r.notes = s.Text(11);
  r.inputs_json = s.Text(12);
  r.calibration_json = s.Text(13);
  r.released = s.Int(14) != 0;
  if (!s.IsNull(15)) r.certificate = CertificateRecord{s.Int(15), s.Double(16), s.Text(17)};
  if (!s.IsNull(18)) r.digest_json = s.Text(18);
  return r;
}

Result<std::vector<StoredRun>> ReadRuns(Statement& s, const std::string& what) {
  std::vector<StoredRun> runs;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) runs.push_back(ReadRun(s));
  if (rc != SQLITE_DONE) return s.status(what);
  return runs;
}

Result<std::optional<StoredRun>> ReadOptionalRun(Statement& s, const std::string& what) {
  Result<std::vector<StoredRun>> runs = ReadRuns(s, what);
  if (!runs.ok()) return runs.status();
  if (runs->empty()) return std::optional<StoredRun>();
  return std::optional<StoredRun>(std::move(runs->front()));
}

// "accepted" or "rejected"; kNotFound when the device has no such run.
Result<std::string> RunStatus(sqlite3* db, const std::string& device, std::int64_t run_id) {
  Statement s(db, "SELECT status FROM runs WHERE device = ? AND run_id = ?");
  s.Bind(1, device).Bind(2, run_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) {
    return Status::NotFound("device " + device + " has no run " + std::to_string(run_id));
  }
  if (rc != SQLITE_ROW) return s.status("read a run's status");
  return s.Text(0);
}

// The first column of every row, as text.
Result<std::vector<std::string>> ReadTexts(Statement& s, const std::string& what) {
  std::vector<std::string> texts;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) texts.push_back(s.Text(0));
  if (rc != SQLITE_DONE) return s.status(what);
  return texts;
}

// A row of the audit trail; device and run_id are NULL for what concerns neither.
Status Audit(sqlite3* db, double at, const std::string& actor, const char* action,
             const std::optional<std::string>& device, std::optional<std::int64_t> run_id,
             const std::string& detail) {
  Statement s(db, "INSERT INTO audit (at, actor, action, device, run_id, detail) "
                  "VALUES (?, ?, ?, ?, ?, ?)");
  s.Bind(1, at).Bind(2, actor).Bind(3, std::string(action)).Bind(4, device).Bind(5, run_id)
      .Bind(6, detail);
  return s.Step() == SQLITE_DONE ? Status::Ok() : s.status("write the audit row");
}

// The database's PRAGMA application_id once its user_version counts in the
// numbering both engines share ("IMC1"). Before it (application_id 0), SQLite's
// migrations were numbered on their own: 1-3 as now, then its 0004 and 0005, which
// are 0005 and 0006 now (a larger number is no database of that time's).
constexpr int kSharedNumberingId = 0x494D4331;
int SharedNumber(int own_number) {
  return own_number == 4 || own_number == 5 ? own_number + 1 : own_number;
}

// Applies the migrations a database lacks; PRAGMA user_version counts those applied.
Status Migrate(sqlite3* db, const std::string& path) {
  WriteTransaction tx(db);
  if (!tx.begun().ok()) return tx.begun();
  int current = 0;
  {
    Statement version(db, "PRAGMA user_version");
    if (version.Step() != SQLITE_ROW) return version.status("read the schema version");
    current = static_cast<int>(version.Int(0));
    Statement id(db, "PRAGMA application_id");
    if (id.Step() != SQLITE_ROW) return id.status("read the application id");
    if (id.Int(0) != kSharedNumberingId) current = SharedNumber(current);
  }
  const int known = static_cast<int>(kSqliteMigrations.size());
  if (current > known) {
    return Status::Internal(path + ": the database has schema version " +
                            std::to_string(current) + ", newer than this imucald knows (" +
                            std::to_string(known) +
                            "); run a newer imucald, or restore a backup made by this one");
  }
  for (int i = current; i < known; ++i) {
    const std::string sql(kSqliteMigrations[i].content);
    if (Status s = Exec(db, sql.c_str()); !s.ok()) {
      return s.WithContext(path + ": migration " + std::string(kSqliteMigrations[i].name));
    }
  }
  for (const std::string& pragma : {"PRAGMA user_version = " + std::to_string(known),
                                  "PRAGMA application_id = " + std::to_string(kSharedNumberingId)}) {
    if (Status s = Exec(db, pragma.c_str()); !s.ok()) return s;
  }
  return tx.Commit();
}

}  // namespace

class SqliteStore::Connection {
 public:
  Connection(SqliteStore* store, sqlite3* db) : store_(store), db_(db) {}
  ~Connection() { store_->Return(db_); }
  sqlite3* get() const { return db_; }

 private:
  SqliteStore* store_;
  sqlite3* db_;
};

int SqliteStore::SchemaVersion() { return static_cast<int>(kSqliteMigrations.size()); }

Result<std::unique_ptr<SqliteStore>> SqliteStore::Open(const SqliteOptions& options) {
  std::vector<sqlite3*> connections;
  const auto fail = [&](Status s) {
    for (sqlite3* db : connections) sqlite3_close(db);
    return s;
  };
  // SQLite's memory statistics take one process-wide mutex on every allocation,
  // which the many HTTP workers would contend on; imucald does not read them.
  static const int kNoMemStatus = sqlite3_config(SQLITE_CONFIG_MEMSTATUS, 0);
  (void)kNoMemStatus;  // SQLITE_MISUSE when SQLite was initialised already: harmless
  // The pool, and the connections for ChangeVersion.
  for (int i = 0; i < std::max(1, options.connections) + kVersionReaders; ++i) {
    sqlite3* db = nullptr;
    const int rc = sqlite3_open_v2(options.path.c_str(), &db,
                                   SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE |
                                       SQLITE_OPEN_NOMUTEX,
                                   nullptr);
    if (rc != SQLITE_OK) {
      const std::string message = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
      sqlite3_close(db);
      return fail(Status::Internal(options.path + ": cannot open the database: " + message));
    }
    connections.push_back(db);
    sqlite3_busy_timeout(db, options.busy_timeout_ms);  // until the store counts waits
    for (const char* pragma : {"PRAGMA foreign_keys = ON", "PRAGMA synchronous = NORMAL"}) {
      if (Status s = Exec(db, pragma); !s.ok()) return fail(s.WithContext(options.path));
    }
    if (i == 0) {
      {
        Statement wal(db, "PRAGMA journal_mode = WAL");
        if (wal.Step() != SQLITE_ROW || wal.Text(0) != "wal") {
          return fail(Status::Internal(options.path + ": cannot switch the database to WAL mode"));
        }
      }
      if (Status s = Migrate(db, options.path); !s.ok()) return fail(s);
    }
  }
  struct stat file {};
  if (::stat(options.path.c_str(), &file) != 0) {
    return fail(Status::Internal(options.path + ": cannot read the database file's identity: " +
                                 std::strerror(errno)));
  }
  return std::unique_ptr<SqliteStore>(
      new SqliteStore(options, std::move(connections), file.st_dev, file.st_ino));
}

SqliteStore::SqliteStore(const SqliteOptions& options, std::vector<sqlite3*> connections,
                         dev_t file_dev, ino_t file_ino)
    : idle_(connections.begin(), connections.end() - kVersionReaders),
      all_(std::move(connections)),
      options_(options),
      file_dev_(file_dev),
      file_ino_(file_ino) {
  for (sqlite3* db : all_) sqlite3_busy_handler(db, &SqliteStore::OnBusy, this);
  for (int i = 0; i < kVersionReaders; ++i) {
    VersionReader& r = version_readers_[i];
    r.db = all_[all_.size() - kVersionReaders + i];
    sqlite3_prepare_v3(r.db, "PRAGMA data_version", -1, SQLITE_PREPARE_PERSISTENT, &r.stmt,
                       nullptr);
  }
}

// Waits as SQLite's own busy timeout does (short sleeps growing to 100 ms, until
// busy_timeout_ms in all), counting each wait.
int SqliteStore::OnBusy(void* arg, int attempt) {
  static constexpr int kDelaysMs[] = {1, 2, 5, 10, 15, 20, 25, 25, 25, 50, 50, 100};
  constexpr int kSteps = sizeof kDelaysMs / sizeof kDelaysMs[0];
  auto* store = static_cast<SqliteStore*>(arg);
  int waited = 0;
  for (int i = 0; i < attempt; ++i) waited += kDelaysMs[std::min(i, kSteps - 1)];
  if (waited >= store->options_.busy_timeout_ms) return 0;
  ++store->busy_waits_;
  const int delay = std::min(kDelaysMs[std::min(attempt, kSteps - 1)], store->options_.busy_timeout_ms - waited);
  std::this_thread::sleep_for(std::chrono::milliseconds(delay));
  return 1;
}

SqliteStore::~SqliteStore() {
  if (copy_) (void)Exec(copy_->get(), "ROLLBACK");  // a copy never ended
  copy_.reset();
  for (VersionReader& r : version_readers_) sqlite3_finalize(r.stmt);
  for (sqlite3* db : all_) sqlite3_close(db);
}

SqliteStore::Connection SqliteStore::Acquire() {
  std::unique_lock<std::mutex> lock(mutex_);
  available_.wait(lock, [&] { return !idle_.empty(); });
  sqlite3* db = idle_.back();
  idle_.pop_back();
  return Connection(this, db);
}

void SqliteStore::Return(sqlite3* db) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    idle_.push_back(db);
  }
  available_.notify_one();
}

Result<Store::Inserted> SqliteStore::InsertRun(const NewRun& run) {
  // Compressed before the write lock is taken: it is most of an upload's storing.
  std::vector<std::string> compressed;
  for (const RawFile& f : run.raw_files) {
    Result<std::string> zlib = CompressRawFile(f.content);
    if (!zlib.ok()) return zlib.status();
    compressed.push_back(std::move(zlib.value()));
  }
  Result<std::unique_lock<std::mutex>> writer = LockForWrite();
  if (!writer.ok()) return writer.status();
  Connection c = Acquire();
  sqlite3* db = c.get();
  WriteTransaction tx(db);
  if (!tx.begun().ok()) return tx.begun();
  {
    Statement existing(db, RunQuery("WHERE r.device = ? AND r.content_sha256 = ?").c_str());
    existing.Bind(1, run.device).Bind(2, run.content_sha256);
    Result<std::optional<StoredRun>> found = ReadOptionalRun(existing, "look for the same upload");
    if (!found.ok()) return found.status();
    if (*found) return Inserted{std::move(**found), false};
  }
  Statement device(db, "INSERT OR IGNORE INTO devices (serial, created_at) VALUES (?, ?)");
  device.Bind(1, run.device).Bind(2, run.uploaded_at_unix_s);
  if (device.Step() != SQLITE_DONE) return device.status("create the device");
  Statement insert(db,
                   "INSERT INTO runs (device, kind, mode, content_sha256, recorded_at, "
                   "uploaded_at, status, operator, rig, notes, inputs) "
                   "VALUES (?, ?, ?, ?, ?, ?, 'accepted', ?, ?, ?, ?)");
  insert.Bind(1, run.device).Bind(2, run.kind).Bind(3, run.mode).Bind(4, run.content_sha256)
      .Bind(5, run.recorded_at_unix_s).Bind(6, run.uploaded_at_unix_s).Bind(7, run.operator_name)
      .Bind(8, run.rig).Bind(9, run.notes).Bind(10, run.inputs_json);
  if (insert.Step() != SQLITE_DONE) return insert.status("store the run");
  const std::int64_t run_id = sqlite3_last_insert_rowid(db);
  Statement calibration(db, "INSERT INTO calibrations (run_id, document, digest) VALUES (?, ?, ?)");
  calibration.Bind(1, run_id).Bind(2, run.calibration_json).Bind(3, run.digest_json);
  if (calibration.Step() != SQLITE_DONE) return calibration.status("store the calibration");
  for (const PositionRecord& p : run.positions) {
    Statement s(db, "INSERT INTO positions (run_id, position, file, orientation, samples, "
                    "statistics) VALUES (?, ?, ?, ?, ?, ?)");
    s.Bind(1, run_id).Bind(2, std::int64_t{p.position}).Bind(3, p.file).Bind(4, p.orientation)
        .Bind(5, p.samples).Bind(6, p.statistics_json);
    if (s.Step() != SQLITE_DONE) return s.status("store a position");
  }
  for (std::size_t i = 0; i < run.raw_files.size(); ++i) {
    const RawFile& f = run.raw_files[i];
    Statement s(db, "INSERT INTO raw_files (run_id, name, size, sha256, zlib) "
                    "VALUES (?, ?, ?, ?, ?)");
    s.Bind(1, run_id).Bind(2, f.name).Bind(3, static_cast<std::int64_t>(f.content.size()))
        .Bind(4, f.sha256);
    s.BindBlob(5, compressed[i]);
    if (s.Step() != SQLITE_DONE) return s.status("store an uploaded file");
  }
  if (Status s = Audit(db, run.uploaded_at_unix_s, run.actor, "upload", run.device, run_id,
                       run.content_sha256);
      !s.ok()) {
    return s;
  }
  Statement stored(db, RunQuery("WHERE r.run_id = ?").c_str());
  stored.Bind(1, run_id);
  Result<std::optional<StoredRun>> result = ReadOptionalRun(stored, "read the stored run");
  if (!result.ok()) return result.status();
  if (Status s = tx.Commit(); !s.ok()) return s;
  return Inserted{std::move(**result), true};
}

Result<std::optional<StoredRun>> SqliteStore::GetRun(const std::string& device,
                                                     std::int64_t run_id) {
  Connection c = Acquire();
  Statement s(c.get(), RunQuery("WHERE r.device = ? AND r.run_id = ?").c_str());
  s.Bind(1, device).Bind(2, run_id);
  return ReadOptionalRun(s, "read a run");
}

Result<std::vector<StoredRun>> SqliteStore::RunsWithoutDigest(int limit) {
  Connection c = Acquire();
  Statement s(c.get(), RunQuery("WHERE c.digest IS NULL ORDER BY c.run_id LIMIT ?").c_str());
  s.Bind(1, std::int64_t{limit});
  return ReadRuns(s, "read runs without a digest");
}

Status SqliteStore::SetDigest(std::int64_t run_id, const std::string& digest_json) {
  Result<std::unique_lock<std::mutex>> writer = LockForWrite();
  if (!writer.ok()) return writer.status();
  Connection c = Acquire();
  Statement s(c.get(), "UPDATE calibrations SET digest = ? WHERE run_id = ?");
  s.Bind(1, digest_json).Bind(2, run_id);
  return s.Step() == SQLITE_DONE ? Status::Ok() : s.status("store a run's digest");
}

Result<std::vector<StoredRun>> SqliteStore::ListRuns(const std::string& device, int limit,
                                                     const std::optional<RunCursor>& cursor) {
  Connection c = Acquire();
  Statement s(c.get(),
              RunQuery("WHERE r.device = ?1 AND (?2 IS NULL OR r.recorded_at < ?2 OR "
                       "(r.recorded_at = ?2 AND r.run_id < ?3)) "
                       "ORDER BY r.recorded_at DESC, r.run_id DESC LIMIT ?4")
                  .c_str());
  s.Bind(1, device).Bind(4, std::int64_t{limit});
  if (cursor) s.Bind(2, cursor->recorded_at_unix_s).Bind(3, cursor->run_id);
  return ReadRuns(s, "list runs");
}

Result<std::vector<StoredRun>> SqliteStore::AcceptedRuns(const std::string& device,
                                                         const std::string& kind) {
  Connection c = Acquire();
  Statement s(c.get(), RunQuery("WHERE r.device = ? AND r.kind = ? AND r.status = 'accepted' "
                                "ORDER BY r.recorded_at, r.run_id")
                           .c_str());
  s.Bind(1, device).Bind(2, kind);
  return ReadRuns(s, "list accepted runs");
}

Result<std::optional<StoredRun>> SqliteStore::ReleasedRun(const std::string& device,
                                                           const std::string& kind) {
  // By the releases key, not a sort over the device's whole history.
  Connection c = Acquire();
  Statement released(c.get(), RunQuery("WHERE r.run_id = (SELECT run_id FROM releases "
                                       "WHERE device = ? AND kind = ?) AND r.status = 'accepted'")
                                  .c_str());
  released.Bind(1, device).Bind(2, kind);
  return ReadOptionalRun(released, "find the released run");
}

Result<std::optional<StoredRun>> SqliteStore::LatestRun(const std::string& device,
                                                         const std::string& kind) {
  Connection c = Acquire();
  Statement latest(c.get(), RunQuery("WHERE r.device = ? AND r.kind = ? AND r.status = 'accepted' "
                                     "ORDER BY r.recorded_at DESC, r.run_id DESC LIMIT 1")
                                .c_str());
  latest.Bind(1, device).Bind(2, kind);
  return ReadOptionalRun(latest, "find the latest accepted run");
}

Result<std::optional<DeviceRecord>> SqliteStore::GetDevice(const std::string& serial) {
  Connection c = Acquire();
  Statement s(c.get(), "SELECT serial, created_at, (SELECT COUNT(*) FROM runs WHERE device = serial) "
                       "FROM devices WHERE serial = ?");
  s.Bind(1, serial);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<DeviceRecord>();
  if (rc != SQLITE_ROW) return s.status("read a device");
  DeviceRecord d{s.Text(0), s.Double(1), s.Int(2), {}, std::nullopt};
  Statement releases(c.get(), "SELECT kind, run_id FROM releases WHERE device = ? ORDER BY kind");
  releases.Bind(1, serial);
  for (int step; (step = releases.Step()) != SQLITE_DONE;) {
    if (step != SQLITE_ROW) return releases.status("read a device's releases");
    d.released_runs[releases.Text(0)] = releases.Int(1);
  }
  Statement latest(c.get(), RunQuery("WHERE r.device = ? AND r.status = 'accepted' "
                                     "ORDER BY r.recorded_at DESC, r.run_id DESC LIMIT 1")
                                .c_str());
  latest.Bind(1, serial);
  Result<std::optional<StoredRun>> run = ReadOptionalRun(latest, "read a device's latest run");
  if (!run.ok()) return run.status();
  d.latest = std::move(run.value());
  return std::optional<DeviceRecord>(std::move(d));
}

Result<std::vector<std::string>> SqliteStore::DeviceSerials(
    int limit, const std::optional<std::string>& after_serial) {
  Connection c = Acquire();
  Statement s(c.get(), "SELECT serial FROM devices WHERE ?1 IS NULL OR serial > ?1 "
                       "ORDER BY serial LIMIT ?2");
  s.Bind(1, after_serial).Bind(2, std::int64_t{limit});
  return ReadTexts(s, "list devices");
}

Status SqliteStore::Release(const std::string& device, std::int64_t run_id,
                            const std::string& actor) {
  Result<std::unique_lock<std::mutex>> writer = LockForWrite();
  if (!writer.ok()) return writer.status();
  Connection c = Acquire();
  sqlite3* db = c.get();
  WriteTransaction tx(db);
  if (!tx.begun().ok()) return tx.begun();
  Result<std::string> status = RunStatus(db, device, run_id);
  if (!status.ok()) return status.status();
  if (*status != "accepted") {
    return Status::Conflict("run " + std::to_string(run_id) +
                            " was rejected; a rejected run cannot be released");
  }
  // The run replaces the released run of its kind.
  Statement update(db, "INSERT OR REPLACE INTO releases (device, kind, run_id) "
                       "SELECT device, kind, run_id FROM runs WHERE run_id = ?");
  update.Bind(1, run_id);
  if (update.Step() != SQLITE_DONE) return update.status("release the run");
  const double now = NowUnixSeconds();
  Statement number(db, "INSERT OR IGNORE INTO certificates (run_id, issued_at, released_by) "
                       "VALUES (?, ?, ?)");
  number.Bind(1, run_id).Bind(2, now).Bind(3, actor);
  if (number.Step() != SQLITE_DONE) return number.status("number the certificate");
  if (Status a = Audit(db, now, actor, "release", device, run_id, ""); !a.ok()) return a;
  return tx.Commit();
}

Result<std::int64_t> SqliteStore::AddProfileVersion(const std::string& subject,
                                                    const std::string& document_json,
                                                    const std::string& actor) {
  Result<std::unique_lock<std::mutex>> writer = LockForWrite();
  if (!writer.ok()) return writer.status();
  Connection c = Acquire();
  sqlite3* db = c.get();
  WriteTransaction tx(db);
  if (!tx.begun().ok()) return tx.begun();
  Statement next(db, "SELECT COALESCE(MAX(version), 0) + 1 FROM profiles WHERE subject = ?");
  next.Bind(1, subject);
  if (next.Step() != SQLITE_ROW) return next.status("number the profile version");
  const std::int64_t version = next.Int(0);
  const double now = NowUnixSeconds();
  Statement insert(db, "INSERT INTO profiles (subject, version, document, actor, created_at) "
                       "VALUES (?, ?, ?, ?, ?)");
  insert.Bind(1, subject).Bind(2, version).Bind(3, document_json).Bind(4, actor).Bind(5, now);
  if (insert.Step() != SQLITE_DONE) return insert.status("store the profile");
  if (Status a = Audit(db, now, actor, "profile", ProfileDevice(subject), std::nullopt,
                       subject + " version " + std::to_string(version));
      !a.ok()) {
    return a;
  }
  if (Status s = tx.Commit(); !s.ok()) return s;
  return version;
}

Result<std::vector<ProfileVersion>> SqliteStore::ProfileVersions(const std::string& subject) {
  Connection c = Acquire();
  Statement s(c.get(), "SELECT version, document, actor, created_at FROM profiles "
                       "WHERE subject = ? ORDER BY version DESC");
  s.Bind(1, subject);
  std::vector<ProfileVersion> versions;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) {
    versions.push_back({subject, s.Int(0), s.Text(1), s.Text(2), s.Double(3)});
  }
  if (rc != SQLITE_DONE) return s.status("read the profile");
  return versions;
}

Status SqliteStore::Reject(const std::string& device, std::int64_t run_id,
                           const std::string& reason, const std::string& actor) {
  Result<std::unique_lock<std::mutex>> writer = LockForWrite();
  if (!writer.ok()) return writer.status();
  Connection c = Acquire();
  sqlite3* db = c.get();
  WriteTransaction tx(db);
  if (!tx.begun().ok()) return tx.begun();
  Result<std::string> status = RunStatus(db, device, run_id);
  if (!status.ok()) return status.status();
  if (*status == "rejected") {
    return Status::Conflict("run " + std::to_string(run_id) + " is already rejected");
  }
  Statement update(db, "UPDATE runs SET status = 'rejected', reject_reason = ? WHERE run_id = ?");
  update.Bind(1, reason).Bind(2, run_id);
  if (update.Step() != SQLITE_DONE) return update.status("reject the run");
  Statement unrelease(db, "DELETE FROM releases WHERE run_id = ?");
  unrelease.Bind(1, run_id);
  if (unrelease.Step() != SQLITE_DONE) return unrelease.status("withdrawing the release");
  if (Status a = Audit(db, NowUnixSeconds(), actor, "reject", device, run_id, reason); !a.ok()) return a;
  return tx.Commit();
}

Result<bool> SqliteStore::ReadRawFile(const std::string& device, std::int64_t run_id,
                                      const std::string& name, const PieceSink& piece) {
  Connection c = Acquire();
  Statement s(c.get(), "SELECT f.rowid, f.size FROM raw_files f JOIN runs r USING (run_id) "
                       "WHERE r.device = ? AND f.run_id = ? AND f.name = ?");
  s.Bind(1, device).Bind(2, run_id).Bind(3, name);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return false;
  if (rc != SQLITE_ROW) return s.status("read an uploaded file");
  sqlite3_blob* opened = nullptr;
  if (sqlite3_blob_open(c.get(), "main", "raw_files", "zlib", s.Int(0), 0, &opened) != SQLITE_OK) {
    sqlite3_blob_close(opened);
    return SqlError(c.get(), "read an uploaded file");
  }
  const std::unique_ptr<sqlite3_blob, int (*)(sqlite3_blob*)> blob(opened, sqlite3_blob_close);
  RawFileInflater inflater(static_cast<std::size_t>(s.Int(1)), piece);
  const int total = sqlite3_blob_bytes(blob.get());
  std::string part(std::min(total, 1 << 20), '\0');
  for (int at = 0; at < total;) {
    const int n = std::min(static_cast<int>(part.size()), total - at);
    if (sqlite3_blob_read(blob.get(), part.data(), n, at) != SQLITE_OK) {
      return SqlError(c.get(), "read an uploaded file");
    }
    if (Status added = inflater.Add(std::string_view(part.data(), n)); !added.ok()) return added;
    at += n;
  }
  if (Status end = inflater.Finish(); !end.ok()) return end;
  return true;
}

Result<std::optional<std::string>> SqliteStore::KeptCertificate(std::int64_t run_id,
                                                                CertificateForm form) {
  Connection c = Acquire();
  const std::string sql = std::string("SELECT ") + CertificateColumn(form) +
                          " FROM certificates WHERE run_id = ?";
  Statement s(c.get(), sql.c_str());
  s.Bind(1, run_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<std::string>();
  if (rc != SQLITE_ROW) return s.status("read a kept certificate");
  if (s.IsNull(0)) return std::optional<std::string>();
  return std::optional<std::string>(s.Blob(0));
}

Result<std::string> SqliteStore::KeepCertificate(std::int64_t run_id, CertificateForm form,
                                                 const std::string& document) {
  {
    Result<std::unique_lock<std::mutex>> writer = LockForWrite();
    if (!writer.ok()) return writer.status();
    Connection c = Acquire();
    const std::string column = CertificateColumn(form);
    const std::string sql = "UPDATE certificates SET " + column + " = ? WHERE run_id = ? AND " +
                            column + " IS NULL";
    Statement s(c.get(), sql.c_str());
    s.BindBlob(1, document).Bind(2, run_id);
    if (s.Step() != SQLITE_DONE) return s.status("keep a certificate");
  }
  Result<std::optional<std::string>> kept = KeptCertificate(run_id, form);
  if (!kept.ok()) return kept.status();
  if (!*kept) return Status::NotFound("run " + std::to_string(run_id) + " has no certificate number");
  return std::move(**kept);
}

Result<std::optional<ApiKey>> SqliteStore::FindKey(const std::string& key_id) {
  Connection c = Acquire();
  Statement s(c.get(), "SELECT key_id, name, scope, secret_sha256, created_at, revoked_at "
                       "FROM api_keys WHERE key_id = ?");
  s.Bind(1, key_id);
  const int rc = s.Step();
  if (rc == SQLITE_DONE) return std::optional<ApiKey>();
  if (rc != SQLITE_ROW) return s.status("read a key");
  ApiKey k{s.Text(0), s.Text(1), ParseScope(s.Text(2)).value(), s.Text(3), s.Double(4),
           std::nullopt};
  if (!s.IsNull(5)) k.revoked_at_unix_s = s.Double(5);
  return std::optional<ApiKey>(std::move(k));
}

Result<bool> SqliteStore::VersionReader::Changed() {
  const int rc = sqlite3_step(stmt);
  const std::int64_t now = sqlite3_column_int64(stmt, 0);
  sqlite3_reset(stmt);
  if (rc != SQLITE_ROW) return SqlError(db, "read the data version");
  const bool changed = now != data_version;
  data_version = now;
  return changed;
}

Result<std::int64_t> SqliteStore::ChangeVersion() {
  // A free reader, else the first, waited for.
  VersionReader* r = nullptr;
  for (VersionReader& candidate : version_readers_) {
    if (candidate.mutex.try_lock()) {
      r = &candidate;
      break;
    }
  }
  if (r == nullptr) {
    r = &version_readers_.front();
    r->mutex.lock();
  }
  {
    std::lock_guard<std::mutex> lock(r->mutex, std::adopt_lock);
    Result<bool> changed = r->Changed();
    if (!changed.ok()) return changed.status();
    if (!*changed) return change_version_.load();
    if (r == &version_readers_.front()) return ++change_version_;
  }
  // Seen by another reader: the first one counts it, unless it did already.
  VersionReader& counter = version_readers_.front();
  std::lock_guard<std::mutex> lock(counter.mutex);
  Result<bool> changed = counter.Changed();
  if (!changed.ok()) return changed.status();
  return *changed ? ++change_version_ : change_version_.load();
}

Result<std::unique_lock<std::mutex>> SqliteStore::LockForWrite() {
  std::unique_lock<std::mutex> lock(write_mutex_);
  if (Status s = CheckFile(); !s.ok()) return s;
  return lock;
}

Status SqliteStore::CheckFile() const {
  struct stat now {};
  if (::stat(options_.path.c_str(), &now) != 0) {
    return Status::Unavailable(options_.path +
                               ": the database file is gone (deleted or moved while imucald "
                               "ran); nothing more is stored: put it back, or restore a backup, "
                               "and restart imucald");
  }
  if (now.st_dev != file_dev_ || now.st_ino != file_ino_) {
    return Status::Unavailable(options_.path +
                               ": another file took the database file's place while imucald "
                               "ran; nothing more is stored: restart imucald to serve it");
  }
  return Status::Ok();
}

Status SqliteStore::CheckReady() {
  if (Status s = CheckFile(); !s.ok()) return s;
  {
    Connection c = Acquire();
    Statement s(c.get(), "PRAGMA user_version");
    if (s.Step() != SQLITE_ROW) return s.status("read the schema version");
    if (s.Int(0) != SchemaVersion()) {
      return Status::Unavailable("schema version " + std::to_string(s.Int(0)) + ", expected " +
                                 std::to_string(SchemaVersion()));
    }
  }
  const std::filesystem::path file = std::filesystem::absolute(options_.path);
  struct statvfs fs{};
  if (::statvfs(file.parent_path().c_str(), &fs) == 0) {
    const std::uint64_t free_bytes = static_cast<std::uint64_t>(fs.f_bavail) * fs.f_frsize;
    if (free_bytes < options_.min_free_bytes) {
      return Status::Unavailable(std::string(kDiskFull) + ": " + std::to_string(free_bytes >> 10) +
                                 " KB free on the file system of " + file.string() +
                                 ", less than the " + std::to_string(options_.min_free_bytes >> 20) +
                                 " MB an upload may need");
    }
  }
  return Status::Ok();
}

Status SqliteStore::AddKey(const ApiKey& key) {
  Result<std::unique_lock<std::mutex>> writer = LockForWrite();
  if (!writer.ok()) return writer.status();
  Connection c = Acquire();
  Statement s(c.get(), "INSERT INTO api_keys (key_id, name, scope, secret_sha256, created_at) "
                       "VALUES (?, ?, ?, ?, ?)");
  s.Bind(1, key.key_id).Bind(2, key.name).Bind(3, std::string(Name(key.scope)))
      .Bind(4, key.secret_sha256).Bind(5, key.created_at_unix_s);
  if (s.Step() == SQLITE_DONE) return Status::Ok();
  if ((sqlite3_errcode(c.get()) & 0xff) == SQLITE_CONSTRAINT) {
    return Status::Conflict("a key with id " + key.key_id + " exists");
  }
  return s.status("store the key");
}

Result<std::vector<ApiKey>> SqliteStore::ListKeys() {
  // The connection goes back to the pool before FindKey takes one.
  const Result<std::vector<std::string>> ids = [&] {
    Connection c = Acquire();
    Statement s(c.get(), "SELECT key_id FROM api_keys ORDER BY created_at, key_id");
    return ReadTexts(s, "list keys");
  }();
  if (!ids.ok()) return ids.status();
  std::vector<ApiKey> keys;
  for (const std::string& id : *ids) {
    Result<std::optional<ApiKey>> k = FindKey(id);
    if (!k.ok()) return k.status();
    keys.push_back(**k);
  }
  return keys;
}

Status SqliteStore::RevokeKey(const std::string& key_id, double now_unix_s) {
  Result<std::unique_lock<std::mutex>> writer = LockForWrite();
  if (!writer.ok()) return writer.status();
  Connection c = Acquire();
  Statement s(c.get(), "UPDATE api_keys SET revoked_at = ? WHERE key_id = ? AND revoked_at IS NULL");
  s.Bind(1, now_unix_s).Bind(2, key_id);
  if (s.Step() != SQLITE_DONE) return s.status("revoking the key");
  if (sqlite3_changes(c.get()) == 0) {
    return Status::NotFound("no active key " + key_id);
  }
  return Status::Ok();
}

Result<TableCounts> SqliteStore::Counts() {
  Connection c = Acquire();
  Statement s(c.get(),
              "SELECT (SELECT COUNT(*) FROM devices), (SELECT COUNT(*) FROM runs), "
              "(SELECT COUNT(*) FROM calibrations), (SELECT COUNT(*) FROM positions), "
              "(SELECT COUNT(*) FROM raw_files), (SELECT COUNT(*) FROM releases), "
              "(SELECT COUNT(*) FROM audit), "
              "(SELECT COUNT(*) FROM api_keys), (SELECT COUNT(*) FROM profiles), "
              "(SELECT COUNT(*) FROM certificates)");
  if (s.Step() != SQLITE_ROW) return s.status("count rows");
  return TableCounts{s.Int(0), s.Int(1), s.Int(2), s.Int(3), s.Int(4),
                     s.Int(5), s.Int(6), s.Int(7), s.Int(8), s.Int(9)};
}

Status SqliteStore::Backup(const std::string& destination) {
  if (std::FILE* existing = std::fopen(destination.c_str(), "rb")) {
    std::fclose(existing);
    return Status::InvalidInput(destination + " exists; a backup never overwrites a file");
  }
  Connection c = Acquire();
  Statement s(c.get(), "VACUUM INTO ?");
  s.Bind(1, destination);
  if (s.Step() != SQLITE_DONE) return s.status("backing up to " + destination);
  return Status::Ok();
}

Status SqliteStore::IntegrityCheck() {
  Connection c = Acquire();
  Statement s(c.get(), "PRAGMA integrity_check");
  std::string found;
  int rc;
  while ((rc = s.Step()) == SQLITE_ROW) found += (found.empty() ? "" : "; ") + s.Text(0);
  if (rc != SQLITE_DONE) return s.status("check integrity");
  return found == "ok" ? Status::Ok() : Status::Internal("integrity_check: " + found);
}

Status SqliteStore::ReadRows(const TableSpec& table, const Page& visit) {
  constexpr std::size_t kPage = 500;
  Connection c = Acquire();
  if (Status s = Exec(c.get(), "BEGIN"); !s.ok()) return s;  // one snapshot
  const std::string sql = SelectSql(table);
  Statement s(c.get(), sql.c_str());
  std::vector<Row> rows;
  Status result = Status::Ok();
  int rc = SQLITE_OK;  // set by the first Step: the loop runs it at least once
  while (result.ok() && (rc = s.Step()) == SQLITE_ROW) {
    Row& row = rows.emplace_back();
    for (int i = 0; i < static_cast<int>(table.columns.size()); ++i) {
      if (s.IsNull(i)) {
        row.emplace_back();
        continue;
      }
      switch (table.columns[i].type) {
        case ColumnSpec::Type::kReal: {
          char buf[32];
          std::snprintf(buf, sizeof buf, "%.17g", s.Double(i));
          row.emplace_back(buf);
          break;
        }
        case ColumnSpec::Type::kInteger: row.emplace_back(std::to_string(s.Int(i))); break;
        case ColumnSpec::Type::kText: row.emplace_back(s.Text(i)); break;
        case ColumnSpec::Type::kBlob: row.emplace_back(s.Blob(i)); break;
      }
    }
    if (rows.size() == kPage) {
      result = visit(rows);
      rows.clear();
    }
  }
  if (result.ok() && rc != SQLITE_DONE) result = s.status(std::string("read ") + table.name);
  if (result.ok() && !rows.empty()) result = visit(rows);
  (void)Exec(c.get(), "COMMIT");
  return result;
}

Status SqliteStore::BeginCopy() {
  copy_ = std::make_unique<Connection>(Acquire());
  if (Status s = Exec(copy_->get(), "BEGIN IMMEDIATE"); !s.ok()) {
    copy_.reset();
    return s;
  }
  return Status::Ok();
}

Status SqliteStore::WriteRows(const TableSpec& table, const std::vector<Row>& rows) {
  const std::string sql = InsertSql(table, false);
  for (const Row& row : rows) {
    Statement s(copy_->get(), sql.c_str());
    for (int i = 0; i < static_cast<int>(row.size()); ++i) {
      const Cell& cell = row[static_cast<std::size_t>(i)];
      if (!cell) {
        s.Bind(i + 1, std::optional<std::string>());
        continue;
      }
      switch (table.columns[static_cast<std::size_t>(i)].type) {
        case ColumnSpec::Type::kReal: s.Bind(i + 1, std::strtod(cell->c_str(), nullptr)); break;
        case ColumnSpec::Type::kInteger:
          s.Bind(i + 1, static_cast<std::int64_t>(std::strtoll(cell->c_str(), nullptr, 10)));
          break;
        case ColumnSpec::Type::kText: s.Bind(i + 1, *cell); break;
        case ColumnSpec::Type::kBlob: s.BindBlob(i + 1, *cell); break;
      }
    }
    if (s.Step() != SQLITE_DONE) return s.status(std::string("write a row of ") + table.name);
  }
  return Status::Ok();
}

Status SqliteStore::EndCopy() {
  // AUTOINCREMENT's counters follow the copied ids by themselves.
  Status s = Exec(copy_->get(), "COMMIT");
  if (!s.ok()) (void)Exec(copy_->get(), "ROLLBACK");
  copy_.reset();
  return s;
}

}  // namespace imucal
