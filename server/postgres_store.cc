// PostgreSQL store: the only file that speaks libpq.
#include "server/postgres_store.h"

#include <libpq-fe.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstring>

#include "domain/rfc3339.h"
#include "server/embedded.h"
#include "server/raw_file_codec.h"
#include "server/run_query.h"

namespace imucal {
namespace {

// Held while migrations run, so that replicas starting together migrate once.
constexpr long long kMigrationLock = 7427001;

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// A query's parameters, as text (binary where marked), NULL where absent.
class Params {
 public:
  Params& Add(const std::string& v) {
    values_.push_back(v);
    null_.push_back(false);
    binary_.push_back(0);
    return *this;
  }
  Params& Add(std::int64_t v) { return Add(std::to_string(v)); }
  Params& Add(double v) { return Add(Number(v)); }
  Params& Add(const char* v) { return Add(std::string(v)); }
  Params& Add(const std::optional<std::string>& v) {
    if (v) return Add(*v);
    values_.emplace_back();
    null_.push_back(true);
    binary_.push_back(0);
    return *this;
  }
  Params& AddBinary(std::string v) {
    Add(v);
    binary_.back() = 1;
    return *this;
  }

  int size() const { return static_cast<int>(values_.size()); }
  std::vector<const char*> Values() const {
    std::vector<const char*> out;
    for (std::size_t i = 0; i < values_.size(); ++i) out.push_back(null_[i] ? nullptr : values_[i].data());
    return out;
  }
  std::vector<int> Lengths() const {
    std::vector<int> out;
    for (const std::string& v : values_) out.push_back(static_cast<int>(v.size()));
    return out;
  }
  const std::vector<int>& Formats() const { return binary_; }

 private:
  std::vector<std::string> values_;
  std::vector<bool> null_;
  std::vector<int> binary_;
};

struct ResultDeleter {
  void operator()(PGresult* r) const { PQclear(r); }
};
using ResultPtr = std::unique_ptr<PGresult, ResultDeleter>;

// A libpq message without its trailing newline.
std::string Message(const char* m) {
  std::string s = m ? m : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// What a failed statement means: the database gone or too slow (kUnavailable: a
// retry may succeed), a unique violation (kConflict), or a fault.
Status StatementError(PGconn* conn, const PGresult* r, const std::string& what) {
  if (PQstatus(conn) != CONNECTION_OK) {
    return Status::Unavailable("the database is unavailable (" + what + "): " +
                               Message(PQerrorMessage(conn)));
  }
  const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  const std::string sqlstate = state ? state : "";
  const std::string message = Message(r ? PQresultErrorMessage(r) : PQerrorMessage(conn));
  if (sqlstate == "23505") return Status::Conflict(what + ": " + message);
  // No SQLSTATE: libpq's own error, the server never answered ("could not send
  // data to server", "server closed the connection unexpectedly" before the
  // connection is marked bad): the connection failed, as above.
  if (sqlstate.empty()) {
    return Status::Unavailable("the database is unavailable (" + what + "): " + message);
  }
  // query_canceled (a statement timeout), serialization or deadlock, too many
  // connections, the server shutting down, insufficient resources.
  if (sqlstate == "57014" || sqlstate == "40001" || sqlstate == "40P01" ||
      sqlstate.starts_with("08") || sqlstate.starts_with("53") || sqlstate.starts_with("57P")) {
    return Status::Unavailable("the database could not " + what + " now: " + message);
  }
  return Status::Internal("postgresql: could not " + what + ": " + message);
}

Result<ResultPtr> Exec(PGconn* conn, const char* sql, const Params& params, const std::string& what) {
  const std::vector<const char*> values = params.Values();
  const std::vector<int> lengths = params.Lengths();
  ResultPtr r(PQexecParams(conn, sql, params.size(), nullptr, values.data(), lengths.data(),
                           params.Formats().data(), 0));
  const ExecStatusType status = r ? PQresultStatus(r.get()) : PGRES_FATAL_ERROR;
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
    return StatementError(conn, r.get(), what);
  }
  return r;
}

Status ExecStatus(PGconn* conn, const char* sql, const Params& params, const std::string& what) {
  Result<ResultPtr> r = Exec(conn, sql, params, what);
  return r.ok() ? Status::Ok() : r.status();
}

// A script of statements (a migration), by the simple query protocol.
Status ExecScript(PGconn* conn, const std::string& sql, const std::string& what) {
  ResultPtr r(PQexec(conn, sql.c_str()));
  const ExecStatusType status = r ? PQresultStatus(r.get()) : PGRES_FATAL_ERROR;
  // An empty query: a migration of comments alone (one the engine does not need).
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK && status != PGRES_EMPTY_QUERY) {
    return StatementError(conn, r.get(), what);
  }
  return Status::Ok();
}

std::string Text(const PGresult* r, int row, int col) {
  return std::string(PQgetvalue(r, row, col), static_cast<std::size_t>(PQgetlength(r, row, col)));
}
bool IsNull(const PGresult* r, int row, int col) { return PQgetisnull(r, row, col) != 0; }
std::int64_t Int(const PGresult* r, int row, int col) {
  std::int64_t v = 0;
  const char* p = PQgetvalue(r, row, col);
  std::from_chars(p, p + PQgetlength(r, row, col), v);
  return v;
}
double Double(const PGresult* r, int row, int col) { return std::strtod(PQgetvalue(r, row, col), nullptr); }
bool Bool(const PGresult* r, int row, int col) { return PQgetvalue(r, row, col)[0] == 't'; }

// BEGIN ... COMMIT on one connection, rolled back unless Commit() succeeds.
class Transaction {
 public:
  explicit Transaction(PGconn* conn) : conn_(conn), begun_(ExecStatus(conn, "BEGIN", {}, "begin a transaction")) {}
  ~Transaction() {
    if (begun_.ok() && !committed_) PQclear(PQexec(conn_, "ROLLBACK"));
  }
  const Status& begun() const { return begun_; }
  Status Commit() {
    Status s = ExecStatus(conn_, "COMMIT", {}, "commit");
    committed_ = s.ok();
    return s;
  }

 private:
  PGconn* conn_;
  Status begun_;
  bool committed_ = false;
};

std::vector<StoredRun> ReadRuns(const PGresult* r) {
  std::vector<StoredRun> runs;
  for (int i = 0; i < PQntuples(r); ++i) {
    StoredRun run;
    run.run_id = Int(r, i, 0);
    run.device = Text(r, i, 1);
    run.kind = Text(r, i, 2);
    run.mode = Text(r, i, 3);
    run.content_sha256 = Text(r, i, 4);
    run.recorded_at_unix_s = Double(r, i, 5);
    run.uploaded_at_unix_s = Double(r, i, 6);
    run.accepted = Text(r, i, 7) == "accepted";
    if (!IsNull(r, i, 8)) run.reject_reason = Text(r, i, 8);
    run.operator_name = Text(r, i, 9);
    run.rig = Text(r, i, 10);
    run.notes = Text(r, i, 11);
    run.inputs_json = Text(r, i, 12);
    run.calibration_json = Text(r, i, 13);
    run.released = Bool(r, i, 14);
    if (!IsNull(r, i, 15)) {
      run.certificate = CertificateRecord{Int(r, i, 15), Double(r, i, 16), Text(r, i, 17)};
    }
    if (!IsNull(r, i, 18)) run.digest_json = Text(r, i, 18);
    runs.push_back(std::move(run));
  }
  return runs;
}

Result<std::optional<StoredRun>> OneRun(PGconn* conn, const std::string& sql, const Params& params,
                                        const std::string& what) {
  Result<ResultPtr> r = Exec(conn, sql.c_str(), params, what);
  if (!r.ok()) return r.status();
  std::vector<StoredRun> runs = ReadRuns(r->get());
  if (runs.empty()) return std::optional<StoredRun>();
  return std::optional<StoredRun>(std::move(runs.front()));
}

// A row of the audit trail; device and run_id are NULL for what concerns neither.
Status Audit(PGconn* conn, double at, const std::string& actor, const char* action,
             const std::optional<std::string>& device, std::optional<std::int64_t> run_id,
             const std::string& detail) {
  const std::optional<std::string> run =
      run_id ? std::optional<std::string>(std::to_string(*run_id)) : std::nullopt;
  return ExecStatus(conn, "INSERT INTO audit (at, actor, action, device, run_id, detail) "
                          "VALUES ($1, $2, $3, $4, $5, $6)",
                    Params().Add(at).Add(actor).Add(action).Add(device).Add(run).Add(detail),
                    "write the audit row");
}

// "accepted" or "rejected", the run's row locked until the transaction ends;
// kNotFound when the device has no such run.
Result<std::string> LockRunStatus(PGconn* conn, const std::string& device, std::int64_t run_id) {
  Result<ResultPtr> r = Exec(conn, "SELECT status FROM runs WHERE device = $1 AND run_id = $2 FOR UPDATE",
                             Params().Add(device).Add(run_id), "read a run's status");
  if (!r.ok()) return r.status();
  if (PQntuples(r->get()) == 0) {
    return Status::NotFound("device " + device + " has no run " + std::to_string(run_id));
  }
  return Text(r->get(), 0, 0);
}

PGconn* Connect(const PostgresOptions& o) {
  const std::string timeout = std::to_string(o.connect_timeout_s);
  const std::string options = "-c statement_timeout=" + std::to_string(o.statement_timeout_ms);
  // Defaults first: the URI, expanded last, overrides what it sets itself.
  const char* keywords[] = {"application_name", "connect_timeout", "options", "keepalives",
                            "keepalives_idle", "keepalives_interval", "keepalives_count",
                            "tcp_user_timeout", "dbname", nullptr};
  const std::string user_timeout = std::to_string(o.statement_timeout_ms);
  const char* values[] = {"imucald", timeout.c_str(), options.c_str(), "1", "5", "2", "2",
                          user_timeout.c_str(), o.uri.c_str(), nullptr};
  PGconn* conn = PQconnectdbParams(keywords, values, 1);
  // The server's notices ("relation ... already exists, skipping") are not ours to
  // print: every line imucald writes is JSON.
  if (conn) PQsetNoticeProcessor(conn, [](void*, const char*) {}, nullptr);
  return conn;
}

}  // namespace

class PostgresStore::Connection {
 public:
  Connection(PostgresStore* store, PGconn* conn) : store_(store), conn_(conn) {}
  Connection(Connection&& other) noexcept : store_(other.store_), conn_(other.conn_) { other.conn_ = nullptr; }
  Connection& operator=(Connection&&) = delete;
  ~Connection() {
    if (conn_) store_->Return(conn_);
  }
  PGconn* get() const { return conn_; }

 private:
  PostgresStore* store_;
  PGconn* conn_;
};

int PostgresStore::SchemaVersion() { return static_cast<int>(kPostgresMigrations.size()); }

PostgresStore::PostgresStore(const PostgresOptions& options)
    : options_(options), wake_fd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {}

Result<std::unique_ptr<PostgresStore>> PostgresStore::Open(const PostgresOptions& options) {
  std::unique_ptr<PostgresStore> store(new PostgresStore(options));
  Result<Connection> c = store->Acquire();
  if (!c.ok()) return c.status();
  PGconn* conn = c->get();
  // Migrations, once, under the lock: the others wait, then find them applied.
  if (Status s = ExecStatus(conn, "SELECT pg_advisory_lock($1)", Params().Add(std::int64_t{kMigrationLock}),
                            "take the migration lock");
      !s.ok()) {
    return s;
  }
  const auto migrate = [&]() -> Status {
    if (Status s = ExecScript(conn, "CREATE TABLE IF NOT EXISTS schema_migrations (version integer NOT NULL)",
                              "create schema_migrations");
        !s.ok()) {
      return s;
    }
    // `shared`: the version counts in the numbering both engines share. Before it
    // (a table without the column), PostgreSQL's migrations were numbered on their
    // own: 0001 (which held SQLite's 0001-0003) is 0003 now, 0002-0004 are 0004-0006.
    if (Status s = ExecScript(conn, "ALTER TABLE schema_migrations ADD COLUMN IF NOT EXISTS shared "
                                    "boolean NOT NULL DEFAULT false",
                              "add schema_migrations.shared");
        !s.ok()) {
      return s;
    }
    Result<ResultPtr> r =
        Exec(conn, "SELECT version, shared FROM schema_migrations", {}, "read the schema version");
    if (!r.ok()) return r.status();
    int current = PQntuples(r->get()) > 0 ? static_cast<int>(Int(r->get(), 0, 0)) : 0;
    if (PQntuples(r->get()) == 0) {
      if (Status s = ExecScript(conn, "INSERT INTO schema_migrations VALUES (0, true)",
                                "start the schema version");
          !s.ok()) {
        return s;
      }
    } else if (Text(r->get(), 0, 1) != "t") {
      if (current >= 1 && current <= 4) current += 2;  // larger: no database of that time's
      if (Status s = ExecStatus(conn, "UPDATE schema_migrations SET version = $1, shared = true",
                                Params().Add(std::int64_t{current}), "renumber the schema version");
          !s.ok()) {
        return s;
      }
    }
    const int known = SchemaVersion();
    if (current > known) {
      return Status::Unavailable("the database has schema version " + std::to_string(current) +
                                 ", newer than this imucald knows (" + std::to_string(known) +
                                 "): run a newer imucald");
    }
    for (; current < known; ++current) {
      const EmbeddedFile& m = kPostgresMigrations[static_cast<std::size_t>(current)];
      Transaction tx(conn);
      if (!tx.begun().ok()) return tx.begun();
      if (Status s = ExecScript(conn, std::string(m.content), "apply migration " + std::string(m.name));
          !s.ok()) {
        return s;
      }
      if (Status s = ExecStatus(conn, "UPDATE schema_migrations SET version = $1, shared = true",
                                Params().Add(std::int64_t{current + 1}), "record the schema version");
          !s.ok()) {
        return s;
      }
      if (Status s = tx.Commit(); !s.ok()) return s;
    }
    return Status::Ok();
  };
  const Status migrated = migrate();
  (void)ExecStatus(conn, "SELECT pg_advisory_unlock($1)", Params().Add(std::int64_t{kMigrationLock}),
                   "release the migration lock");
  if (!migrated.ok()) return migrated;
  // The rest of the pool now, so that the first requests do not each wait on a
  // connection's authentication (SCRAM's key derivation, on both sides).
  {
    std::vector<Result<Connection>> warm;
    for (int i = 1; i < options.connections; ++i) warm.push_back(store->Acquire());
  }
  store->listener_ = std::thread([s = store.get()] { s->Listen(); });
  return store;
}

PostgresStore::~PostgresStore() {
  if (copy_) PQclear(PQexec(copy_->get(), "ROLLBACK"));  // a copy never ended
  copy_.reset();
  stopping_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);
  if (listener_.joinable()) listener_.join();
  for (PGconn* conn : idle_) PQfinish(conn);
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

Result<PostgresStore::Connection> PostgresStore::Acquire() {
  PGconn* conn = nullptr;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    if (idle_.empty() && open_ >= options_.connections) {
      ++lock_waits_;
      available_.wait(lock, [&] { return !idle_.empty() || open_ < options_.connections; });
    }
    if (!idle_.empty()) {
      conn = idle_.back();
      idle_.pop_back();
    } else if (std::chrono::steady_clock::now() < retry_after_) {
      // The server failed a connection a moment ago: no request waits on another
      // attempt (a connect timeout each, were it unreachable).
      return Status::Unavailable("the database is unavailable: " + down_reason_);
    } else {
      ++open_;  // made below, outside the lock
    }
  }
  if (conn == nullptr) {
    conn = Connect(options_);
  } else {
    // An idle connection the server closed (a restart) has its socket readable:
    // seen here, without a round trip, rather than as the next statement's failure.
    pollfd p{PQsocket(conn), POLLIN, 0};
    if (::poll(&p, 1, 0) > 0) PQconsumeInput(conn);
    if (PQstatus(conn) != CONNECTION_OK) PQreset(conn);
  }
  if (conn == nullptr || PQstatus(conn) != CONNECTION_OK) {
    const std::string why = conn ? Message(PQerrorMessage(conn)) : "out of memory";
    if (conn) PQfinish(conn);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --open_;
      retry_after_ = std::chrono::steady_clock::now() + std::chrono::milliseconds(250);
      down_reason_ = why;
    }
    available_.notify_one();
    return Status::Unavailable("the database is unavailable: " + why);
  }
  return Connection(this, conn);
}

void PostgresStore::Return(PGconn* conn) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    idle_.push_back(conn);
  }
  available_.notify_one();
}

void PostgresStore::Changed() { ++change_version_; }

Result<std::int64_t> PostgresStore::ChangeVersion() {
  if (!listening_) return ++change_version_;
  return change_version_.load();
}

void PostgresStore::Listen() {
  PGconn* conn = nullptr;
  while (!stopping_) {
    if (conn == nullptr || PQstatus(conn) != CONNECTION_OK) {
      listening_ = false;
      if (conn) PQfinish(conn);
      conn = Connect(options_);
      if (PQstatus(conn) != CONNECTION_OK || !ExecScript(conn, "LISTEN imucal_changes", "listen").ok()) {
        pollfd wake{wake_fd_, POLLIN, 0};
        ::poll(&wake, 1, 200);  // retried five times a second
        continue;
      }
      ++change_version_;  // changes made while nobody listened were missed
      listening_ = true;
    }
    pollfd p[2] = {{PQsocket(conn), POLLIN, 0}, {wake_fd_, POLLIN, 0}};
    if (::poll(p, 2, 1000) < 0 && errno != EINTR) continue;
    if (!PQconsumeInput(conn)) {
      listening_ = false;  // the connection failed: reconnected above
      continue;
    }
    while (PGnotify* n = PQnotifies(conn)) {
      ++change_version_;
      PQfreemem(n);
    }
  }
  listening_ = false;
  if (conn) PQfinish(conn);
}

Result<Store::Inserted> PostgresStore::InsertRun(const NewRun& run) {
  std::vector<std::string> compressed;
  for (const RawFile& f : run.raw_files) {
    Result<std::string> zlib = CompressRawFile(f.content);
    if (!zlib.ok()) return zlib.status();
    compressed.push_back(std::move(zlib.value()));
  }
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  PGconn* conn = c->get();
  const auto existing = [&]() -> Result<Inserted> {
    Result<std::optional<StoredRun>> found =
        OneRun(conn, RunQuery("WHERE r.device = $1 AND r.content_sha256 = $2"),
               Params().Add(run.device).Add(run.content_sha256), "look for the same upload");
    if (!found.ok()) return found.status();
    if (!*found) return Status::Internal("an upload neither stored nor found");
    return Inserted{std::move(**found), false};
  };
  std::int64_t run_id = 0;
  {
    Transaction tx(conn);
    if (!tx.begun().ok()) return tx.begun();
    if (Status s = ExecStatus(conn, "INSERT INTO devices (serial, created_at) VALUES ($1, $2) "
                                    "ON CONFLICT DO NOTHING",
                              Params().Add(run.device).Add(run.uploaded_at_unix_s), "create the device");
        !s.ok()) {
      return s;
    }
    // The same content stored already, or by another replica at this moment (the
    // insert waits for its transaction, then does nothing): that run is the answer.
    Result<ResultPtr> inserted = Exec(
        conn,
        "INSERT INTO runs (device, kind, mode, content_sha256, recorded_at, uploaded_at, status, "
        "operator, rig, notes, inputs) VALUES ($1, $2, $3, $4, $5, $6, 'accepted', $7, $8, $9, $10) "
        "ON CONFLICT (device, content_sha256) DO NOTHING RETURNING run_id",
        Params().Add(run.device).Add(run.kind).Add(run.mode).Add(run.content_sha256)
            .Add(run.recorded_at_unix_s).Add(run.uploaded_at_unix_s).Add(run.operator_name)
            .Add(run.rig).Add(run.notes).Add(run.inputs_json),
        "store the run");
    if (!inserted.ok()) return inserted.status();
    if (PQntuples(inserted->get()) == 0) return existing();  // rolled back: nothing written
    run_id = Int(inserted->get(), 0, 0);
    if (Status s = ExecStatus(conn,
                              "INSERT INTO calibrations (run_id, document, digest) VALUES ($1, $2, $3)",
                              Params().Add(run_id).Add(run.calibration_json).Add(run.digest_json),
                              "store the calibration");
        !s.ok()) {
      return s;
    }
    for (const PositionRecord& p : run.positions) {
      if (Status s = ExecStatus(conn, "INSERT INTO positions (run_id, position, file, orientation, "
                                      "samples, statistics) VALUES ($1, $2, $3, $4, $5, $6)",
                                Params().Add(run_id).Add(std::int64_t{p.position}).Add(p.file)
                                    .Add(p.orientation).Add(p.samples).Add(p.statistics_json),
                                "store a position");
          !s.ok()) {
        return s;
      }
    }
    for (std::size_t i = 0; i < run.raw_files.size(); ++i) {
      const RawFile& f = run.raw_files[i];
      if (Status s = ExecStatus(conn, "INSERT INTO raw_files (run_id, name, size, sha256, zlib) "
                                      "VALUES ($1, $2, $3, $4, $5)",
                                Params().Add(run_id).Add(f.name)
                                    .Add(static_cast<std::int64_t>(f.content.size())).Add(f.sha256)
                                    .AddBinary(std::move(compressed[i])),
                                "store an uploaded file");
          !s.ok()) {
        return s;
      }
    }
    if (Status s = Audit(conn, run.uploaded_at_unix_s, run.actor, "upload", run.device, run_id,
                         run.content_sha256);
        !s.ok()) {
      return s;
    }
    if (Status s = tx.Commit(); !s.ok()) return s;
  }
  Changed();
  Result<std::optional<StoredRun>> stored =
      OneRun(conn, RunQuery("WHERE r.run_id = $1"), Params().Add(run_id), "read the stored run");
  if (!stored.ok()) return stored.status();
  if (!*stored) return Status::Internal("a stored run vanished");
  return Inserted{std::move(**stored), true};
}

Result<std::optional<StoredRun>> PostgresStore::GetRun(const std::string& device, std::int64_t run_id) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  return OneRun(c->get(), RunQuery("WHERE r.device = $1 AND r.run_id = $2"),
                Params().Add(device).Add(run_id), "read a run");
}

Result<std::vector<StoredRun>> PostgresStore::RunsWithoutDigest(int limit) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Result<ResultPtr> r = Exec(c->get(), RunQuery("WHERE c.digest IS NULL ORDER BY c.run_id LIMIT $1").c_str(),
                             Params().Add(std::int64_t{limit}), "read runs without a digest");
  if (!r.ok()) return r.status();
  return ReadRuns(r->get());
}

Status PostgresStore::SetDigest(std::int64_t run_id, const std::string& digest_json) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  return ExecStatus(c->get(), "UPDATE calibrations SET digest = $1 WHERE run_id = $2",
                    Params().Add(digest_json).Add(run_id), "store a run's digest");
}

Result<std::vector<StoredRun>> PostgresStore::ListRuns(const std::string& device, int limit,
                                                       const std::optional<RunCursor>& cursor) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Params params;
  params.Add(device).Add(std::int64_t{limit});
  std::string sql = RunQuery("WHERE r.device = $1 ");
  if (cursor) {
    params.Add(cursor->recorded_at_unix_s).Add(cursor->run_id);
    sql += "AND (r.recorded_at < $3 OR (r.recorded_at = $3 AND r.run_id < $4)) ";
  }
  sql += "ORDER BY r.recorded_at DESC, r.run_id DESC LIMIT $2";
  Result<ResultPtr> r = Exec(c->get(), sql.c_str(), params, "list runs");
  if (!r.ok()) return r.status();
  return ReadRuns(r->get());
}

Result<std::vector<StoredRun>> PostgresStore::AcceptedRuns(const std::string& device,
                                                           const std::string& kind) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Result<ResultPtr> r = Exec(c->get(),
                             RunQuery("WHERE r.device = $1 AND r.kind = $2 AND r.status = 'accepted' "
                                      "ORDER BY r.recorded_at, r.run_id").c_str(),
                             Params().Add(device).Add(kind), "list accepted runs");
  if (!r.ok()) return r.status();
  return ReadRuns(r->get());
}

Result<std::optional<StoredRun>> PostgresStore::ReleasedRun(const std::string& device,
                                                            const std::string& kind) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  return OneRun(c->get(),
                RunQuery("WHERE r.run_id = (SELECT run_id FROM releases WHERE device = $1 AND kind = $2) "
                         "AND r.status = 'accepted'"),
                Params().Add(device).Add(kind), "find the released run");
}

Result<std::optional<StoredRun>> PostgresStore::LatestRun(const std::string& device,
                                                          const std::string& kind) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  return OneRun(c->get(), RunQuery("WHERE r.device = $1 AND r.kind = $2 AND r.status = 'accepted' "
                                   "ORDER BY r.recorded_at DESC, r.run_id DESC LIMIT 1"),
                Params().Add(device).Add(kind), "find the latest accepted run");
}

Result<std::optional<DeviceRecord>> PostgresStore::GetDevice(const std::string& serial) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  PGconn* conn = c->get();
  Result<ResultPtr> d = Exec(conn, "SELECT serial, created_at, (SELECT COUNT(*) FROM runs WHERE device = $1) "
                                   "FROM devices WHERE serial = $1",
                             Params().Add(serial), "read a device");
  if (!d.ok()) return d.status();
  if (PQntuples(d->get()) == 0) return std::optional<DeviceRecord>();
  DeviceRecord device{Text(d->get(), 0, 0), Double(d->get(), 0, 1), Int(d->get(), 0, 2), {}, std::nullopt};
  Result<ResultPtr> releases = Exec(conn, "SELECT kind, run_id FROM releases WHERE device = $1 ORDER BY kind",
                                    Params().Add(serial), "read a device's releases");
  if (!releases.ok()) return releases.status();
  for (int i = 0; i < PQntuples(releases->get()); ++i) {
    device.released_runs[Text(releases->get(), i, 0)] = Int(releases->get(), i, 1);
  }
  Result<std::optional<StoredRun>> latest =
      OneRun(conn, RunQuery("WHERE r.device = $1 AND r.status = 'accepted' "
                            "ORDER BY r.recorded_at DESC, r.run_id DESC LIMIT 1"),
             Params().Add(serial), "read a device's latest run");
  if (!latest.ok()) return latest.status();
  device.latest = std::move(latest.value());
  return std::optional<DeviceRecord>(std::move(device));
}

Result<std::vector<std::string>> PostgresStore::DeviceSerials(
    int limit, const std::optional<std::string>& after_serial) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Result<ResultPtr> r = Exec(c->get(), "SELECT serial FROM devices WHERE $1::text IS NULL OR serial > $1 "
                                       "ORDER BY serial LIMIT $2",
                             Params().Add(after_serial).Add(std::int64_t{limit}), "list devices");
  if (!r.ok()) return r.status();
  std::vector<std::string> serials;
  for (int i = 0; i < PQntuples(r->get()); ++i) serials.push_back(Text(r->get(), i, 0));
  return serials;
}

Status PostgresStore::Release(const std::string& device, std::int64_t run_id, const std::string& actor) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  PGconn* conn = c->get();
  Transaction tx(conn);
  if (!tx.begun().ok()) return tx.begun();
  // The run's row is locked: a reject of it waits for this release, or it for that.
  Result<std::string> status = LockRunStatus(conn, device, run_id);
  if (!status.ok()) return status.status();
  if (*status != "accepted") {
    return Status::Conflict("run " + std::to_string(run_id) + " was rejected; a rejected run cannot be released");
  }
  if (Status s = ExecStatus(conn, "INSERT INTO releases (device, kind, run_id) "
                                  "SELECT device, kind, run_id FROM runs WHERE run_id = $1 "
                                  "ON CONFLICT (device, kind) DO UPDATE SET run_id = EXCLUDED.run_id",
                            Params().Add(run_id), "release the run");
      !s.ok()) {
    return s;
  }
  const double now = NowUnixSeconds();
  if (Status s = ExecStatus(conn, "INSERT INTO certificates (run_id, issued_at, released_by) "
                                  "VALUES ($1, $2, $3) ON CONFLICT (run_id) DO NOTHING",
                            Params().Add(run_id).Add(now).Add(actor), "number the certificate");
      !s.ok()) {
    return s;
  }
  if (Status s = Audit(conn, now, actor, "release", device, run_id, ""); !s.ok()) return s;
  if (Status s = tx.Commit(); !s.ok()) return s;
  Changed();
  return Status::Ok();
}

Result<std::int64_t> PostgresStore::AddProfileVersion(const std::string& subject,
                                                      const std::string& document_json,
                                                      const std::string& actor) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  PGconn* conn = c->get();
  Transaction tx(conn);
  if (!tx.begun().ok()) return tx.begun();
  // Two writers of one subject: the second waits on the lock, then numbers after the first.
  if (Status s = ExecStatus(conn, "SELECT pg_advisory_xact_lock(hashtext($1))", Params().Add(subject),
                            "lock the profile");
      !s.ok()) {
    return s;
  }
  const double now = NowUnixSeconds();
  Result<ResultPtr> r = Exec(conn, "INSERT INTO profiles (subject, version, document, actor, created_at) "
                                   "SELECT $1::text, COALESCE(MAX(version), 0) + 1, $2::text, $3::text, "
                                   "$4::double precision FROM profiles "
                                   "WHERE subject = $1 RETURNING version",
                             Params().Add(subject).Add(document_json).Add(actor).Add(now),
                             "store the profile");
  if (!r.ok()) return r.status();
  const std::int64_t version = Int(r->get(), 0, 0);
  if (Status s = Audit(conn, now, actor, "profile", ProfileDevice(subject), std::nullopt,
                       subject + " version " + std::to_string(version));
      !s.ok()) {
    return s;
  }
  if (Status s = tx.Commit(); !s.ok()) return s;
  Changed();
  return version;
}

Result<std::vector<ProfileVersion>> PostgresStore::ProfileVersions(const std::string& subject) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Result<ResultPtr> r = Exec(c->get(), "SELECT version, document, actor, created_at FROM profiles "
                                       "WHERE subject = $1 ORDER BY version DESC",
                             Params().Add(subject), "read the profile");
  if (!r.ok()) return r.status();
  std::vector<ProfileVersion> versions;
  for (int i = 0; i < PQntuples(r->get()); ++i) {
    versions.push_back({subject, Int(r->get(), i, 0), Text(r->get(), i, 1), Text(r->get(), i, 2),
                        Double(r->get(), i, 3)});
  }
  return versions;
}

Status PostgresStore::Reject(const std::string& device, std::int64_t run_id, const std::string& reason,
                             const std::string& actor) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  PGconn* conn = c->get();
  Transaction tx(conn);
  if (!tx.begun().ok()) return tx.begun();
  Result<std::string> status = LockRunStatus(conn, device, run_id);
  if (!status.ok()) return status.status();
  if (*status == "rejected") return Status::Conflict("run " + std::to_string(run_id) + " is already rejected");
  if (Status s = ExecStatus(conn, "UPDATE runs SET status = 'rejected', reject_reason = $1 WHERE run_id = $2",
                            Params().Add(reason).Add(run_id), "reject the run");
      !s.ok()) {
    return s;
  }
  if (Status s = ExecStatus(conn, "DELETE FROM releases WHERE run_id = $1", Params().Add(run_id),
                            "withdraw the release");
      !s.ok()) {
    return s;
  }
  if (Status s = Audit(conn, NowUnixSeconds(), actor, "reject", device, run_id, reason); !s.ok()) return s;
  if (Status s = tx.Commit(); !s.ok()) return s;
  Changed();
  return Status::Ok();
}

Result<bool> PostgresStore::ReadRawFile(const std::string& device, std::int64_t run_id,
                                        const std::string& name, const PieceSink& piece) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Result<ResultPtr> r = Exec(c->get(), "SELECT f.size, octet_length(f.zlib) FROM raw_files f "
                                       "JOIN runs r USING (run_id) "
                                       "WHERE r.device = $1 AND f.run_id = $2 AND f.name = $3",
                             Params().Add(device).Add(run_id).Add(name), "read an uploaded file");
  if (!r.ok()) return r.status();
  if (PQntuples(r->get()) == 0) return false;
  RawFileInflater inflater(static_cast<std::size_t>(Int(r->get(), 0, 0)), piece);
  const std::int64_t total = Int(r->get(), 0, 1);
  // The column is stored uncompressed (STORAGE EXTERNAL), so that a part is read
  // without the parts before it.
  constexpr std::int64_t kPart = 1 << 20;
  for (std::int64_t at = 0; at < total; at += kPart) {
    Result<ResultPtr> part = Exec(c->get(), "SELECT substring(zlib FROM $1 FOR $2) FROM raw_files "
                                            "WHERE run_id = $3 AND name = $4",
                                  Params().Add(at + 1).Add(kPart).Add(run_id).Add(name),
                                  "read an uploaded file");
    if (!part.ok()) return part.status();
    if (PQntuples(part->get()) == 0) return Status::Internal("postgresql: a stored file went away");
    std::size_t length = 0;
    unsigned char* bytes = PQunescapeBytea(
        reinterpret_cast<const unsigned char*>(PQgetvalue(part->get(), 0, 0)), &length);
    if (bytes == nullptr) return Status::Internal("postgresql: cannot read a stored file's bytes");
    const Status added = inflater.Add(std::string_view(reinterpret_cast<const char*>(bytes), length));
    PQfreemem(bytes);
    if (!added.ok()) return added;
  }
  if (Status end = inflater.Finish(); !end.ok()) return end;
  return true;
}

Result<std::optional<std::string>> PostgresStore::KeptCertificate(std::int64_t run_id,
                                                                  CertificateForm form) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  const std::string sql = std::string("SELECT ") + CertificateColumn(form) +
                          " FROM certificates WHERE run_id = $1";
  Result<ResultPtr> r = Exec(c->get(), sql.c_str(), Params().Add(run_id), "read a kept certificate");
  if (!r.ok()) return r.status();
  if (PQntuples(r->get()) == 0 || IsNull(r->get(), 0, 0)) return std::optional<std::string>();
  if (form == CertificateForm::kHtml) return std::optional<std::string>(Text(r->get(), 0, 0));
  std::size_t length = 0;
  unsigned char* bytes =
      PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(r->get(), 0, 0)), &length);
  if (bytes == nullptr) return Status::Internal("postgresql: cannot read a kept certificate's bytes");
  std::string document(reinterpret_cast<const char*>(bytes), length);
  PQfreemem(bytes);
  return std::optional<std::string>(std::move(document));
}

Result<std::string> PostgresStore::KeepCertificate(std::int64_t run_id, CertificateForm form,
                                                   const std::string& document) {
  {
    Result<Connection> c = Acquire();
    if (!c.ok()) return c.status();
    const std::string column = CertificateColumn(form);
    const std::string sql = "UPDATE certificates SET " + column + " = $1 WHERE run_id = $2 AND " +
                            column + " IS NULL";
    Params params;
    if (form == CertificateForm::kPdf) {
      params.AddBinary(document);
    } else {
      params.Add(document);
    }
    if (Status s = ExecStatus(c->get(), sql.c_str(), params.Add(run_id), "keep a certificate");
        !s.ok()) {
      return s;
    }
  }
  Changed();
  Result<std::optional<std::string>> kept = KeptCertificate(run_id, form);
  if (!kept.ok()) return kept.status();
  if (!*kept) return Status::NotFound("run " + std::to_string(run_id) + " has no certificate number");
  return std::move(**kept);
}

Result<std::optional<ApiKey>> PostgresStore::FindKey(const std::string& key_id) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Result<ResultPtr> r = Exec(c->get(), "SELECT key_id, name, scope, secret_sha256, created_at, revoked_at "
                                       "FROM api_keys WHERE key_id = $1",
                             Params().Add(key_id), "read a key");
  if (!r.ok()) return r.status();
  if (PQntuples(r->get()) == 0) return std::optional<ApiKey>();
  const PGresult* k = r->get();
  ApiKey key{Text(k, 0, 0), Text(k, 0, 1), ParseScope(Text(k, 0, 2)).value(), Text(k, 0, 3),
             Double(k, 0, 4), std::nullopt};
  if (!IsNull(k, 0, 5)) key.revoked_at_unix_s = Double(k, 0, 5);
  return std::optional<ApiKey>(std::move(key));
}

Status PostgresStore::AddKey(const ApiKey& key) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Status s = ExecStatus(c->get(), "INSERT INTO api_keys (key_id, name, scope, secret_sha256, created_at) "
                                  "VALUES ($1, $2, $3, $4, $5)",
                        Params().Add(key.key_id).Add(key.name).Add(std::string(Name(key.scope)))
                            .Add(key.secret_sha256).Add(key.created_at_unix_s),
                        "store the key");
  if (s.code() == StatusCode::kConflict) return Status::Conflict("a key with id " + key.key_id + " exists");
  if (s.ok()) Changed();
  return s;
}

Result<std::vector<ApiKey>> PostgresStore::ListKeys() {
  std::vector<std::string> ids;
  {
    Result<Connection> c = Acquire();
    if (!c.ok()) return c.status();
    Result<ResultPtr> r = Exec(c->get(), "SELECT key_id FROM api_keys ORDER BY created_at, key_id", {},
                               "list keys");
    if (!r.ok()) return r.status();
    for (int i = 0; i < PQntuples(r->get()); ++i) ids.push_back(Text(r->get(), i, 0));
  }
  std::vector<ApiKey> keys;
  for (const std::string& id : ids) {
    Result<std::optional<ApiKey>> k = FindKey(id);
    if (!k.ok()) return k.status();
    if (*k) keys.push_back(std::move(**k));
  }
  return keys;
}

Status PostgresStore::RevokeKey(const std::string& key_id, double now_unix_s) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Result<ResultPtr> r = Exec(c->get(), "UPDATE api_keys SET revoked_at = $1 WHERE key_id = $2 AND revoked_at IS NULL",
                             Params().Add(now_unix_s).Add(key_id), "revoke the key");
  if (!r.ok()) return r.status();
  if (std::strcmp(PQcmdTuples(r->get()), "0") == 0) return Status::NotFound("no active key " + key_id);
  Changed();
  return Status::Ok();
}

Status PostgresStore::CheckReady() {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Result<ResultPtr> r = Exec(c->get(), "SELECT version FROM schema_migrations", {}, "read the schema version");
  if (!r.ok()) return r.status();
  const int version = PQntuples(r->get()) > 0 ? static_cast<int>(Int(r->get(), 0, 0)) : 0;
  if (version != SchemaVersion()) {
    return Status::Unavailable("schema version " + std::to_string(version) + ", expected " +
                               std::to_string(SchemaVersion()));
  }
  return Status::Ok();
}

Result<TableCounts> PostgresStore::Counts() {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  Result<ResultPtr> r = Exec(c->get(),
                             "SELECT (SELECT COUNT(*) FROM devices), (SELECT COUNT(*) FROM runs), "
                             "(SELECT COUNT(*) FROM calibrations), (SELECT COUNT(*) FROM positions), "
                             "(SELECT COUNT(*) FROM raw_files), (SELECT COUNT(*) FROM releases), "
                             "(SELECT COUNT(*) FROM audit), "
                             "(SELECT COUNT(*) FROM api_keys), (SELECT COUNT(*) FROM profiles), "
                             "(SELECT COUNT(*) FROM certificates)",
                             {}, "count rows");
  if (!r.ok()) return r.status();
  const PGresult* t = r->get();
  return TableCounts{Int(t, 0, 0), Int(t, 0, 1), Int(t, 0, 2), Int(t, 0, 3), Int(t, 0, 4),
                     Int(t, 0, 5), Int(t, 0, 6), Int(t, 0, 7), Int(t, 0, 8), Int(t, 0, 9)};
}

Status PostgresStore::Backup(const std::string&) {
  return Status::InvalidInput("a PostgreSQL store is backed up with PostgreSQL's own tools: "
                              "pg_dump, or base backups with WAL archiving (pg_basebackup)");
}

Status PostgresStore::ReadRows(const TableSpec& table, const Page& visit) {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  PGconn* conn = c->get();
  Transaction tx(conn);
  if (!tx.begun().ok()) return tx.begun();
  const std::string what = std::string("read ") + table.name;
  if (Status s = ExecStatus(conn, "SET TRANSACTION ISOLATION LEVEL REPEATABLE READ, READ ONLY", {}, what);
      !s.ok()) {
    return s;
  }
  const std::string declare = "DECLARE copy_rows NO SCROLL CURSOR FOR " + SelectSql(table);
  if (Status s = ExecStatus(conn, declare.c_str(), {}, what); !s.ok()) return s;
  for (;;) {
    Result<ResultPtr> r = Exec(conn, "FETCH 500 FROM copy_rows", {}, what);
    if (!r.ok()) return r.status();
    const PGresult* t = r->get();
    if (PQntuples(t) == 0) return tx.Commit();
    std::vector<Row> rows(static_cast<std::size_t>(PQntuples(t)));
    for (int i = 0; i < PQntuples(t); ++i) {
      Row& row = rows[static_cast<std::size_t>(i)];
      for (int j = 0; j < PQnfields(t); ++j) {
        if (IsNull(t, i, j)) {
          row.emplace_back();
        } else if (table.columns[static_cast<std::size_t>(j)].type == ColumnSpec::Type::kBlob) {
          std::size_t size = 0;
          unsigned char* bytes =
              PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(t, i, j)), &size);
          if (bytes == nullptr) return Status::Internal(what + ": cannot decode a bytea value");
          row.emplace_back(std::string(reinterpret_cast<const char*>(bytes), size));
          PQfreemem(bytes);
        } else {
          row.emplace_back(Text(t, i, j));  // double precision prints exactly (extra_float_digits 1)
        }
      }
    }
    if (Status s = visit(rows); !s.ok()) return s;
  }
}

Status PostgresStore::BeginCopy() {
  Result<Connection> c = Acquire();
  if (!c.ok()) return c.status();
  copy_ = std::make_unique<Connection>(std::move(c.value()));
  if (Status s = ExecStatus(copy_->get(), "BEGIN", {}, "begin the copy"); !s.ok()) {
    copy_.reset();
    return s;
  }
  return Status::Ok();
}

Status PostgresStore::WriteRows(const TableSpec& table, const std::vector<Row>& rows) {
  const std::string sql = InsertSql(table, true);
  const std::string what = std::string("write a row of ") + table.name;
  for (const Row& row : rows) {
    Params params;
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (row[i] && table.columns[i].type == ColumnSpec::Type::kBlob) {
        params.AddBinary(*row[i]);
      } else {
        params.Add(row[i]);
      }
    }
    if (Status s = ExecStatus(copy_->get(), sql.c_str(), params, what); !s.ok()) return s;
  }
  return Status::Ok();
}

Status PostgresStore::EndCopy() {
  PGconn* conn = copy_->get();
  Status s = Status::Ok();
  for (const char* sql :
       {"SELECT setval(pg_get_serial_sequence('runs', 'run_id'), COALESCE(MAX(run_id), 0) + 1, false) FROM runs",
        "SELECT setval(pg_get_serial_sequence('audit', 'id'), COALESCE(MAX(id), 0) + 1, false) FROM audit",
        "SELECT setval(pg_get_serial_sequence('certificates', 'number'), COALESCE(MAX(number), 0) + 1, false) "
        "FROM certificates",
        "COMMIT"}) {
    if (s = ExecStatus(conn, sql, {}, "end the copy"); !s.ok()) break;
  }
  if (!s.ok()) PQclear(PQexec(conn, "ROLLBACK"));
  copy_.reset();
  if (s.ok()) Changed();
  return s;
}

}  // namespace imucal
