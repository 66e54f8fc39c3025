// Files compiled into imucald (server/embed.cmake): the schema migrations of each
// store, the OpenAPI document and the dashboard.
#pragma once

#include <string_view>
#include <vector>

namespace imucal {

struct EmbeddedFile {
  std::string_view name;     // e.g. "0001_runs.sql"
  std::string_view content;
};

extern const std::vector<EmbeddedFile> kSqliteMigrations;    // migrations/sqlite/*.sql, in name order
extern const std::vector<EmbeddedFile> kPostgresMigrations;  // migrations/postgresql/*.sql
extern const std::vector<EmbeddedFile> kOpenApi;     // http/openapi.json
extern const std::vector<EmbeddedFile> kWeb;         // web/*.html, *.js, *.css: the dashboard

}  // namespace imucal
