// Which store a --db value names.
#include "server/open_store.h"

#include "domain/run_digest.h"
#include "server/postgres_store.h"
#include "server/sqlite_store.h"

namespace imucal {

namespace {

Result<std::unique_ptr<Store>> OpenEngine(const std::string& db, const StoreSettings& settings) {
  if (db.starts_with("postgresql://") || db.starts_with("postgres://")) {
    Result<std::unique_ptr<PostgresStore>> store =
        PostgresStore::Open({.uri = db, .connections = settings.connections});
    if (!store.ok()) return store.status().WithContext(DescribeStore(db));
    return std::unique_ptr<Store>(std::move(store.value()));
  }
  Result<std::unique_ptr<SqliteStore>> store =
      SqliteStore::Open({.path = db, .connections = settings.connections});
  if (!store.ok()) return store.status();
  return std::unique_ptr<Store>(std::move(store.value()));
}

}  // namespace

Result<std::unique_ptr<Store>> OpenStore(const std::string& db, const StoreSettings& settings) {
  if (db.empty()) return Status::InvalidInput("--db is empty: give a file path or a postgresql:// URI");
  Result<std::unique_ptr<Store>> store = OpenEngine(db, settings);
  if (!store.ok()) return store.status();
  if (Status s = FillDigests(**store); !s.ok()) return s.WithContext(DescribeStore(db));
  return store;
}

std::string DescribeStore(const std::string& db) {
  const std::size_t scheme = db.find("://");
  if (scheme == std::string::npos) return db;
  const std::size_t at = db.find('@', scheme);
  const std::size_t colon = db.find(':', scheme + 3);
  if (at == std::string::npos || colon == std::string::npos || colon > at) return db;
  return db.substr(0, colon) + ":***" + db.substr(at);
}

}  // namespace imucal
