// The storage the API needs, declared here and implemented in server/ (SQLite),
// built in imucald's main from --db. Narrow on purpose: a second backend
// (PostgreSQL) must fit behind it without the API changing.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <functional>
#include <string_view>
#include <vector>

#include "core/status.h"

namespace imucal {

// What a key may do; each scope includes the ones before it.
enum class Scope { kRead = 1, kWrite = 2, kAdmin = 3 };
std::string_view Name(Scope scope);  // "read", "write", "admin"
Result<Scope> ParseScope(std::string_view name);

struct ApiKey {
  std::string key_id;         // public half of the key, shown in lists and the audit
  std::string name;
  Scope scope = Scope::kRead;
  std::string secret_sha256;  // hex SHA-256 of the secret half; the secret is never stored
  double created_at_unix_s = 0;
  std::optional<double> revoked_at_unix_s;
};

struct PositionRecord {  // one pose of a six-position run
  int position = 0;      // 0..5 in the order +x, -x, +y, -y, +z, -z
  std::string file;
  std::string orientation;
  std::int64_t samples = 0;
  std::string statistics_json;
};

enum class CertificateForm { kPdf, kHtml };

struct RawFile {  // an uploaded recording, kept so a run can be recomputed
  std::string name;
  std::string_view content;  // the request's bytes, not a copy: must outlive InsertRun
  std::string sha256;        // hex, of content
};

struct NewRun {
  std::string device;
  std::string kind;            // a RunKind's name (domain/run_kind.h)
  std::string mode;            // "standard", "seed"
  std::string content_sha256;  // of the inputs that determine the calibration
  double recorded_at_unix_s = 0;
  double uploaded_at_unix_s = 0;
  std::string operator_name, rig, notes;
  std::string inputs_json;       // the options and files the calibration used
  std::string calibration_json;  // the calibration object (DESIGN.md)
  std::optional<std::string> digest_json;  // what summaries read of it (domain/run_digest.h)
  std::vector<PositionRecord> positions;
  std::vector<RawFile> raw_files;
  std::string actor;  // key id, for the audit
};

// The certificate number a run gets when it is first released: unique in the
// store and never reused, kept by the run when it is released again or rejected.
struct CertificateRecord {
  std::int64_t number = 0;
  double issued_at_unix_s = 0;  // the first release
  std::string released_by;      // key id of the admin who released it
};

struct StoredRun {
  std::int64_t run_id = 0;
  std::string device, kind, mode, content_sha256;
  double recorded_at_unix_s = 0;
  double uploaded_at_unix_s = 0;
  bool accepted = true;
  std::optional<std::string> reject_reason;
  bool released = false;
  std::optional<CertificateRecord> certificate;
  std::string operator_name, rig, notes;
  std::string inputs_json, calibration_json;
  std::optional<std::string> digest_json;  // none for a run stored before migration 0007
};

struct DeviceRecord {
  std::string serial;
  double created_at_unix_s = 0;
  std::int64_t runs = 0;                            // all, rejected included
  std::map<std::string, std::int64_t> released_runs;  // by kind
  std::optional<StoredRun> latest;           // latest accepted run by recorded_at
};

// One version of a profile (domain/profiles.h): what a device model, or one device,
// is held to. A change is a new version; none is edited or deleted.
struct ProfileVersion {
  std::string subject;  // "model:<product code>" or "device:<serial>"
  std::int64_t version = 0;  // 1, 2, ... per subject
  std::string document_json;
  std::string actor;  // key id
  double created_at_unix_s = 0;
};

// The serial a "device:<serial>" subject names, nullopt for a model's: what the
// audit row of a profile change names as its device.
inline std::optional<std::string> ProfileDevice(const std::string& subject) {
  constexpr std::string_view kPrefix = "device:";
  if (subject.compare(0, kPrefix.size(), kPrefix) != 0) return std::nullopt;
  return subject.substr(kPrefix.size());
}

// Position in a device's history, newest first: (recorded_at, run_id) of the last
// run a page returned.
struct RunCursor {
  double recorded_at_unix_s = 0;
  std::int64_t run_id = 0;
};

// Rows in the tables that make up the store, for operators and tests.
struct TableCounts {
  std::int64_t devices = 0, runs = 0, calibrations = 0, positions = 0, raw_files = 0,
               releases = 0, audit = 0, api_keys = 0, profiles = 0, certificates = 0;
};

// API keys: what `imucald keys` administers and the API checks.
class KeyStore {
 public:
  virtual ~KeyStore() = default;
  virtual Result<std::optional<ApiKey>> FindKey(const std::string& key_id) = 0;
  // kConflict when a key with that id exists.
  virtual Status AddKey(const ApiKey& key) = 0;
  // Oldest first, revoked ones included.
  virtual Result<std::vector<ApiKey>> ListKeys() = 0;
  // kNotFound when there is no active key with that id.
  virtual Status RevokeKey(const std::string& key_id, double now_unix_s) = 0;
};

// Every error may also be kUnavailable: the database cannot be reached or written
// now (disk full, server down), and the same call may succeed later.
class Store : public KeyStore {
 public:
  // Stores the run, its calibration, positions, raw files and an audit row in one
  // transaction, creating the device on first use. When the device already has a
  // run with this content_sha256 nothing is written and that run is returned with
  // created = false.
  struct Inserted {
    StoredRun run;
    bool created = false;
  };
  virtual Result<Inserted> InsertRun(const NewRun& run) = 0;

  virtual Result<std::optional<StoredRun>> GetRun(const std::string& device,
                                                  std::int64_t run_id) = 0;
  // Newest first (recorded_at, then run_id), at most `limit`, after `cursor`.
  virtual Result<std::vector<StoredRun>> ListRuns(const std::string& device, int limit,
                                                  const std::optional<RunCursor>& cursor) = 0;
  // Accepted runs of a kind, oldest first: the input of run-to-run statistics.
  virtual Result<std::vector<StoredRun>> AcceptedRuns(const std::string& device,
                                                      const std::string& kind) = 0;
  // The device's latest accepted run of a kind (recorded_at, then run_id).
  virtual Result<std::optional<StoredRun>> LatestRun(const std::string& device,
                                                     const std::string& kind) = 0;
  // The device's released run of a kind, if it is accepted.
  virtual Result<std::optional<StoredRun>> ReleasedRun(const std::string& device,
                                                       const std::string& kind) = 0;
  // The device's released run of a kind when there is one, else its latest
  // accepted run of that kind: the policy, over both engines (domain/store.cc).
  Result<std::optional<StoredRun>> CurrentRun(const std::string& device, const std::string& kind);

  virtual Result<std::optional<DeviceRecord>> GetDevice(const std::string& serial) = 0;
  // Serials in order, at most `limit`, after `after_serial`.
  virtual Result<std::vector<std::string>> DeviceSerials(
      int limit, const std::optional<std::string>& after_serial) = 0;
  // The devices of DeviceSerials, each as GetDevice reads it.
  Result<std::vector<DeviceRecord>> ListDevices(int limit,
                                                const std::optional<std::string>& after_serial);

  // Makes the run the released one of its kind and, on its first release, gives it
  // the next certificate number. kNotFound for an unknown run, kConflict for
  // releasing a rejected run.
  virtual Status Release(const std::string& device, std::int64_t run_id,
                         const std::string& actor) = 0;
  // Stores `document_json` as the next version of `subject`'s profile, with an
  // audit row; returns the version number.
  virtual Result<std::int64_t> AddProfileVersion(const std::string& subject,
                                                 const std::string& document_json,
                                                 const std::string& actor) = 0;
  // Every version of the subject's profile, newest first; empty when it has none.
  virtual Result<std::vector<ProfileVersion>> ProfileVersions(const std::string& subject) = 0;

  // Runs without a digest (stored before migration 0007), at most `limit`, and
  // the digest to store for one of them: what FillDigests (domain/run_digest.h) uses.
  virtual Result<std::vector<StoredRun>> RunsWithoutDigest(int limit) = 0;
  virtual Status SetDigest(std::int64_t run_id, const std::string& digest_json) = 0;

  // Marks the run rejected (kept, never deleted); a released run stops being served.
  virtual Status Reject(const std::string& device, std::int64_t run_id,
                        const std::string& reason, const std::string& actor) = 0;

  // Reads a run's uploaded file called `name`, handing its content to `piece` in
  // order, in pieces of at most 256 KiB: the stored (compressed) bytes are read a
  // MiB at a time and inflated as they come, so no copy of the whole file is held.
  // False when the run has no such file. An error from `piece` ends the read and
  // is returned.
  using PieceSink = std::function<Status(std::string_view piece)>;
  virtual Result<bool> ReadRawFile(const std::string& device, std::int64_t run_id,
                                   const std::string& name, const PieceSink& piece) = 0;

  // A released run's certificate in `form` as it was first served, kept so that it
  // is served as the same bytes every time (it is a record); nullopt before that.
  virtual Result<std::optional<std::string>> KeptCertificate(std::int64_t run_id,
                                                            CertificateForm form) = 0;
  // Keeps `document` unless one is kept already, and returns what is kept: when two
  // requests race, the first one kept is every request's. kNotFound when the run
  // has no certificate number.
  virtual Result<std::string> KeepCertificate(std::int64_t run_id, CertificateForm form,
                                              const std::string& document) = 0;

  // A number that grows whenever anything stored changes, through this process or
  // another (`imucald keys revoke` on the same database): what the API's caches
  // are kept at. The API reads it once per request, or once per batch of requests
  // answered from memory, so it must cost at most one trivial query (SQLite: PRAGMA
  // data_version) and may cost none (a counter advanced by change notifications).
  virtual Result<std::int64_t> ChangeVersion() = 0;

  // Ok when the database is reachable, its schema current, and it can take writes
  // (kUnavailable with the reason: disk full, server gone, ...). Cheap enough to
  // call every second.
  virtual Status CheckReady() = 0;

  // How often a writer has had to wait for another (for /metrics).
  virtual std::uint64_t WriteWaits() const = 0;

  virtual Result<TableCounts> Counts() = 0;

  // A consistent copy of the whole store at `destination`, taken while the
  // service runs. kInvalidInput where the engine has a tool of its own for it.
  virtual Status Backup(const std::string& destination) = 0;
};

}  // namespace imucal
