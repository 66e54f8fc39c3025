// The store the server tests run against: an SQLite file in the test's directory,
// or, when IMUCAL_TEST_POSTGRES names the file tests/server/test_postgres.sh wrote
// (ctest runs every service test that way too, with the prefix "postgresql."), a new
// database of that server for each test.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "domain/store.h"
#include "tests/file_helpers.h"

namespace imucal::testing {

// The PostgreSQL server's base URI (postgresql://user:password@host:port), or ""
// when the tests run on SQLite.
inline std::string TestPostgresUri() {
  const char* file = std::getenv("IMUCAL_TEST_POSTGRES");
  if (file == nullptr || *file == '\0') return "";
  std::string uri = Slurp(file);
  while (!uri.empty() && (uri.back() == '\n' || uri.back() == ' ')) uri.pop_back();
  return uri;
}

// A new, empty database on the test server, named for the test; its URI.
inline std::string NewPostgresDatabase(const std::string& base, const std::string& test) {
  std::string name = "t";
  name += std::to_string(::getpid());
  name += '_';
  name += std::to_string(std::hash<std::string>{}(test) % 1000000007);
  std::string command = "PGOPTIONS='-c client_min_messages=warning' psql '";
  command += base;
  command += "/postgres' -qX -v ON_ERROR_STOP=1 -c 'DROP DATABASE IF EXISTS ";
  command += name;
  command += "' -c 'CREATE DATABASE ";
  command += name;
  command += "' >/dev/null";
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  return base + "/" + name;
}

// A run's uploaded file, read whole through ReadRawFile; nullopt when it has none.
inline Result<std::optional<std::string>> StoredFile(Store& store, const std::string& device,
                                                     std::int64_t run_id,
                                                     const std::string& name) {
  std::string content;
  std::size_t pieces = 0;
  Result<bool> found = store.ReadRawFile(device, run_id, name, [&](std::string_view piece) {
    EXPECT_LE(piece.size(), 256u << 10);
    ++pieces;
    content += piece;
    return Status::Ok();
  });
  if (!found.ok()) return found.status();
  if (!*found) return std::optional<std::string>();
  EXPECT_GE(pieces, content.size() / (256u << 10));
  return std::optional<std::string>(std::move(content));
}

// The --db of the current test: `dir`/imucal.db, or a new PostgreSQL database.
inline std::string TestDb(const std::filesystem::path& dir) {
  const std::string base = TestPostgresUri();
  if (base.empty()) return (dir / "imucal.db").string();
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return NewPostgresDatabase(base, std::string(info->test_suite_name()) + "." + info->name());
}

}  // namespace imucal::testing
