// imucald's command line: `serve` flags with IMUCAL_* environment fallbacks, and
// the `keys` subcommands' flags.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/status.h"
#include "server/service.h"

namespace imucal {

// Looks up an environment variable; nullptr when unset.
using Environment = std::function<const char*(const char*)>;

struct ServeConfig {
  std::string db = "imucal.db";  // --db, IMUCAL_DB: a file path (SQLite) or a postgresql:// URI
  int db_pool = 8;                // --db-pool, IMUCAL_DB_POOL: the store's pooled connections
  ServiceConfig service;
};

// `serve` flags: --db DB, --db-pool N, --listen HOST:PORT, --anonymous-read,
// --cors-origins ORIGIN[,ORIGIN...], --max-connections N, --max-upload-mb N,
// --threads N. Each may instead come from IMUCAL_DB, IMUCAL_DB_POOL, IMUCAL_LISTEN,
// IMUCAL_ANONYMOUS_READ (1/true/yes or 0/false/no), IMUCAL_CORS_ORIGINS,
// IMUCAL_MAX_CONNECTIONS, IMUCAL_MAX_UPLOAD_MB, IMUCAL_THREADS; a flag wins over
// its variable.
Result<ServeConfig> ParseServeConfig(const std::vector<std::string>& args, const Environment& env);

// Flags of the form --name VALUE or --name=VALUE (names in `with_value`), and
// positional arguments. Unknown flags are errors.
struct ParsedFlags {
  std::map<std::string, std::string> values;
  std::vector<std::string> positional;
};
Result<ParsedFlags> ParseFlags(const std::vector<std::string>& args,
                               const std::vector<std::string>& with_value,
                               const std::vector<std::string>& switches);

}  // namespace imucal
