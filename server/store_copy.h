// `imucald copy-store --from DB --to DB`: a whole store (devices, runs, their
// calibrations, positions and raw files, releases, keys, audit) into an empty one,
// SQLite to PostgreSQL or back, in one transaction of the destination, then
// verified: every table's row count, every run's content hash, and every raw file's
// SHA-256 of its inflated content, the same on both sides.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"

namespace imucal {

// A column of the tables both stores have, with the type each binds it as.
struct ColumnSpec {
  enum class Type { kText, kInteger, kReal, kBlob };
  const char* name;
  Type type;
};
struct TableSpec {
  const char* name;
  std::vector<ColumnSpec> columns;
  const char* order_by;  // a total order, so that pages do not overlap
};
// The tables, in an order that keeps every foreign key satisfied.
const std::vector<TableSpec>& StoreTables();

// NULL, or the value: numbers as decimal text (reals exact, %.17g), text and
// blobs as their bytes.
using Cell = std::optional<std::string>;
using Row = std::vector<Cell>;

// "SELECT <columns> FROM <table> ORDER BY <order>", and the INSERT of one row with
// positional parameters ("?" for SQLite, "$1".. for PostgreSQL).
std::string SelectSql(const TableSpec& table);
std::string InsertSql(const TableSpec& table, bool numbered_parameters);

// What a store offers the copy, besides the Store interface.
class TableRows {
 public:
  virtual ~TableRows() = default;
  using Page = std::function<Status(const std::vector<Row>& rows)>;
  // Every row of the table in its order, a page of a few hundred at a time, read
  // in one transaction; stops at the first page `visit` refuses.
  virtual Status ReadRows(const TableSpec& table, const Page& visit) = 0;
  // A transaction of the copy: rows written through WriteRows, all committed by
  // EndCopy (which also sets each table's id sequence past the copied ids), none
  // when it is not called.
  virtual Status BeginCopy() = 0;
  virtual Status WriteRows(const TableSpec& table, const std::vector<Row>& rows) = 0;
  virtual Status EndCopy() = 0;
};

// Copies `from` into `to` (which must hold nothing yet) and verifies the copy.
// `progress` is told of each table as it is copied.
Status CopyStore(const std::string& from, const std::string& to,
                 const std::function<void(const std::string& line)>& progress);

}  // namespace imucal
