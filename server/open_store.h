// The store a --db value names, for every imucald command that takes one: a path
// is an SQLite file (the embedded default); a postgresql:// URI is PostgreSQL.
#pragma once

#include <memory>
#include <string>

#include "domain/store.h"

namespace imucal {

struct StoreSettings {
  int connections = 4;  // pooled connections
};

// Opens (creating an SQLite file when missing), migrates, and fills the digests
// of runs stored before they were kept (domain/run_digest.h). Errors name the
// database and say why.
Result<std::unique_ptr<Store>> OpenStore(const std::string& db, const StoreSettings& settings);

// `db` as it may be logged: a URI without its password.
std::string DescribeStore(const std::string& db);

}  // namespace imucal
