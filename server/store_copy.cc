// Copying a whole store, and checking the copy.
#include "server/store_copy.h"

#include <map>
#include <memory>

#include "http/keys.h"
#include "server/open_store.h"
#include "server/raw_file_codec.h"

namespace imucal {
namespace {

using Type = ColumnSpec::Type;

const TableSpec& Table(const char* name) {
  for (const TableSpec& t : StoreTables()) {
    if (std::string(t.name) == name) return t;
  }
  static const TableSpec kNone{"", {}, ""};
  return kNone;
}

Result<TableRows*> RowsOf(Store& store, const std::string& what) {
  auto* rows = dynamic_cast<TableRows*>(&store);
  if (rows == nullptr) return Status::Internal(what + " cannot list its tables");
  return rows;
}

// run_id -> content_sha256 of every run, and (run_id, name) -> sha256 of every raw
// file as its inflated content hashes (not as its row says).
struct Digests {
  std::map<std::string, std::string> runs;
  std::map<std::pair<std::string, std::string>, std::string> files;
};

Result<Digests> DigestsOf(TableRows& store) {
  Digests d;
  if (Status s = store.ReadRows(Table("runs"), [&](const std::vector<Row>& rows) {
        for (const Row& r : rows) d.runs[*r[0]] = *r[4];  // run_id, content_sha256
        return Status::Ok();
      });
      !s.ok()) {
    return s;
  }
  if (Status s = store.ReadRows(Table("raw_files"), [&](const std::vector<Row>& rows) {
        for (const Row& r : rows) {  // run_id, name, size, sha256, zlib
          Result<std::string> content = DecompressRawFile(*r[4], std::stoull(*r[2]));
          if (!content.ok()) return content.status().WithContext("run " + *r[0] + " file " + *r[1]);
          const std::string sha = Sha256Hex(*content);
          if (sha != *r[3]) {
            return Status::Internal("run " + *r[0] + " file " + *r[1] + ": its content hashes to " + sha +
                                    ", its row says " + *r[3]);
          }
          d.files[{*r[0], *r[1]}] = sha;
        }
        return Status::Ok();
      });
      !s.ok()) {
    return s;
  }
  return d;
}

std::int64_t Total(const TableCounts& c) {
  return c.devices + c.runs + c.calibrations + c.positions + c.raw_files + c.releases + c.audit +
         c.api_keys + c.profiles + c.certificates;
}

}  // namespace

std::string SelectSql(const TableSpec& table) {
  std::string sql = "SELECT ";
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    if (i > 0) sql += ", ";
    sql += table.columns[i].name;
  }
  return sql + " FROM " + table.name + " ORDER BY " + table.order_by;
}

std::string InsertSql(const TableSpec& table, bool numbered_parameters) {
  std::string columns, values;
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    if (i > 0) {
      columns += ", ";
      values += ", ";
    }
    columns += table.columns[i].name;
    if (numbered_parameters) {
      values += '$';
      values += std::to_string(i + 1);
    } else {
      values += '?';
    }
  }
  return std::string("INSERT INTO ") + table.name + " (" + columns + ") VALUES (" + values + ")";
}

const std::vector<TableSpec>& StoreTables() {
  static const std::vector<TableSpec> tables = {
      {"devices", {{"serial", Type::kText}, {"created_at", Type::kReal}}, "serial"},
      {"runs",
       {{"run_id", Type::kInteger}, {"device", Type::kText}, {"kind", Type::kText},
        {"mode", Type::kText}, {"content_sha256", Type::kText}, {"recorded_at", Type::kReal},
        {"uploaded_at", Type::kReal}, {"status", Type::kText}, {"reject_reason", Type::kText},
        {"operator", Type::kText}, {"rig", Type::kText}, {"notes", Type::kText},
        {"inputs", Type::kText}},
       "run_id"},
      {"calibrations",
       {{"run_id", Type::kInteger}, {"document", Type::kText}, {"digest", Type::kText}},
       "run_id"},
      {"positions",
       {{"run_id", Type::kInteger}, {"position", Type::kInteger}, {"file", Type::kText},
        {"orientation", Type::kText}, {"samples", Type::kInteger}, {"statistics", Type::kText}},
       "run_id, position"},
      {"raw_files",
       {{"run_id", Type::kInteger}, {"name", Type::kText}, {"size", Type::kInteger},
        {"sha256", Type::kText}, {"zlib", Type::kBlob}},
       "run_id, name"},
      {"releases", {{"device", Type::kText}, {"kind", Type::kText}, {"run_id", Type::kInteger}},
       "run_id"},
      {"api_keys",
       {{"key_id", Type::kText}, {"name", Type::kText}, {"scope", Type::kText},
        {"secret_sha256", Type::kText}, {"created_at", Type::kReal}, {"revoked_at", Type::kReal}},
       "key_id"},
      {"audit",
       {{"id", Type::kInteger}, {"at", Type::kReal}, {"actor", Type::kText}, {"action", Type::kText},
        {"device", Type::kText}, {"run_id", Type::kInteger}, {"detail", Type::kText}},
       "id"},
      {"profiles",
       {{"subject", Type::kText}, {"version", Type::kInteger}, {"document", Type::kText},
        {"actor", Type::kText}, {"created_at", Type::kReal}},
       "subject, version"},
      {"certificates",
       {{"number", Type::kInteger}, {"run_id", Type::kInteger}, {"issued_at", Type::kReal},
        {"released_by", Type::kText}, {"pdf", Type::kBlob}, {"html", Type::kText}},
       "number"},
  };
  return tables;
}

Status CopyStore(const std::string& from, const std::string& to,
                 const std::function<void(const std::string& line)>& progress) {
  Result<std::unique_ptr<Store>> source = OpenStore(from, {});
  if (!source.ok()) return source.status().WithContext("--from");
  Result<std::unique_ptr<Store>> destination = OpenStore(to, {});
  if (!destination.ok()) return destination.status().WithContext("--to");
  Result<TableRows*> in = RowsOf(**source, "--from");
  Result<TableRows*> out = RowsOf(**destination, "--to");
  if (!in.ok()) return in.status();
  if (!out.ok()) return out.status();
  Result<TableCounts> before = (*destination)->Counts();
  if (!before.ok()) return before.status().WithContext("--to");
  if (Total(*before) > 0) {
    return Status::InvalidInput("--to " + DescribeStore(to) + " is not empty (" +
                                std::to_string(before->runs) + " runs, " +
                                std::to_string(before->api_keys) +
                                " keys): copy-store only fills a new store");
  }
  Result<TableCounts> counts = (*source)->Counts();
  if (!counts.ok()) return counts.status().WithContext("--from");

  if (Status s = (*out)->BeginCopy(); !s.ok()) return s.WithContext("--to");
  for (const TableSpec& table : StoreTables()) {
    std::int64_t copied = 0;
    if (Status s = (*in)->ReadRows(table, [&](const std::vector<Row>& rows) {
          copied += static_cast<std::int64_t>(rows.size());
          return (*out)->WriteRows(table, rows);
        });
        !s.ok()) {
      return s.WithContext(std::string("copying ") + table.name + " (nothing was committed)");
    }
    progress(std::string(table.name) + ": " + std::to_string(copied) + " rows");
  }
  if (Status s = (*out)->EndCopy(); !s.ok()) return s.WithContext("--to (nothing was committed)");

  // The copy, read back from the destination as a store of its own.
  Result<TableCounts> after = (*destination)->Counts();
  if (!after.ok()) return after.status().WithContext("--to");
  const std::pair<const char*, std::int64_t TableCounts::*> fields[] = {
      {"devices", &TableCounts::devices},     {"runs", &TableCounts::runs},
      {"calibrations", &TableCounts::calibrations}, {"positions", &TableCounts::positions},
      {"raw_files", &TableCounts::raw_files}, {"releases", &TableCounts::releases},
      {"audit", &TableCounts::audit},         {"api_keys", &TableCounts::api_keys},
      {"profiles", &TableCounts::profiles},   {"certificates", &TableCounts::certificates}};
  for (const auto& [name, field] : fields) {
    if ((*after).*field != (*counts).*field) {
      return Status::Internal(std::string("the copy has ") + std::to_string((*after).*field) + " " +
                              name + " rows, the source " + std::to_string((*counts).*field));
    }
  }
  Result<Digests> want = DigestsOf(**in);
  if (!want.ok()) return want.status().WithContext("--from");
  Result<Digests> got = DigestsOf(**out);
  if (!got.ok()) return got.status().WithContext("--to");
  if (got->runs != want->runs) return Status::Internal("the copy's content hashes differ from the source's");
  if (got->files != want->files) return Status::Internal("the copy's raw files differ from the source's");
  progress("verified: " + std::to_string(after->runs) + " runs with their content hashes, " +
           std::to_string(after->raw_files) + " raw files by the SHA-256 of their content");
  return Status::Ok();
}

}  // namespace imucal
