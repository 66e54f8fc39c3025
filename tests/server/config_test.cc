// imucald serve's flags and IMUCAL_* variables.
#include "server/config.h"

#include <map>

#include <gtest/gtest.h>

namespace imucal {
namespace {

Environment Env(std::map<std::string, std::string> vars) {
  return [vars = std::move(vars)](const char* name) -> const char* {
    auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

TEST(ConfigTest, DefaultsAreALocalFileOnLoopback) {
  Result<ServeConfig> c = ParseServeConfig({}, Env({}));
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->db, "imucal.db");
  EXPECT_EQ(c->service.host, "127.0.0.1");
  EXPECT_EQ(c->service.port, 8080);
  EXPECT_FALSE(c->service.anonymous_read);
}

TEST(ConfigTest, VariablesApplyAndFlagsWin) {
  const Environment env = Env({{"IMUCAL_DB", "/data/a.db"},
                               {"IMUCAL_LISTEN", "0.0.0.0:9000"},
                               {"IMUCAL_ANONYMOUS_READ", "true"},
                               {"IMUCAL_MAX_UPLOAD_MB", "16"},
                               {"IMUCAL_DB_POOL", "5"},
                               {"IMUCAL_MAX_CONNECTIONS", "200"}});
  Result<ServeConfig> c = ParseServeConfig({"--listen", "127.0.0.1:7000", "--threads=3"}, env);
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->db, "/data/a.db");
  EXPECT_EQ(c->service.host, "127.0.0.1");
  EXPECT_EQ(c->service.port, 7000);
  EXPECT_TRUE(c->service.anonymous_read);
  EXPECT_EQ(c->service.max_upload_mb, 16u);
  EXPECT_EQ(c->service.threads, 3);
  EXPECT_EQ(c->db_pool, 5);
  EXPECT_EQ(c->service.max_connections, 200u);
  Result<ServeConfig> flag = ParseServeConfig({"--db-pool", "12"}, env);
  ASSERT_TRUE(flag.ok()) << flag.status().message();
  EXPECT_EQ(flag->db_pool, 12);
}

TEST(ConfigTest, CorsOriginsAreAListOfOriginsOrAStar) {
  Result<ServeConfig> none = ParseServeConfig({}, Env({}));
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->service.cors_origins.empty());  // off by default
  Result<ServeConfig> two = ParseServeConfig(
      {"--cors-origins", "https://lab.example,http://127.0.0.1:5173,http://[::1]:8080"},
      Env({{"IMUCAL_CORS_ORIGINS", "*"}}));
  ASSERT_TRUE(two.ok()) << two.status().message();
  EXPECT_EQ(two->service.cors_origins,
            (std::vector<std::string>{"https://lab.example", "http://127.0.0.1:5173",
                                      "http://[::1]:8080"}));
  Result<ServeConfig> any = ParseServeConfig({}, Env({{"IMUCAL_CORS_ORIGINS", "*"}}));
  ASSERT_TRUE(any.ok()) << any.status().message();
  EXPECT_EQ(any->service.cors_origins, std::vector<std::string>{"*"});
}

TEST(ConfigTest, BadValuesNameTheirSource) {
  const struct {
    std::vector<std::string> args;
    std::map<std::string, std::string> env;
    const char* expected;
  } cases[] = {
      {{"--listen", "8080"}, {}, "--listen: '8080' must be HOST:PORT"},
      {{}, {{"IMUCAL_LISTEN", "host:http"}}, "IMUCAL_LISTEN port: 'http' must be a whole number"},
      {{"--max-upload-mb", "0"}, {}, "--max-upload-mb: '0' must be a whole number from 1"},
      {{}, {{"IMUCAL_ANONYMOUS_READ", "maybe"}}, "IMUCAL_ANONYMOUS_READ: 'maybe' must be"},
      {{"--port", "1"}, {}, "unknown flag --port"},
      {{"--db"}, {}, "flag --db needs a value"},
      {{}, {{"IMUCAL_DB_POOL", "0"}}, "IMUCAL_DB_POOL: '0' must be a whole number from 1 to 256"},
      {{"--max-connections", "0"}, {}, "--max-connections: '0' must be a whole number from 1 to 65536"},
      {{"--cors-origins", "https://lab.example/"}, {}, "--cors-origins: 'https://lab.example/' is not an origin"},
      {{}, {{"IMUCAL_CORS_ORIGINS", "lab.example"}}, "IMUCAL_CORS_ORIGINS: 'lab.example' is not an origin"},
      {{"--cors-origins", "HTTPS://Lab.example"}, {}, "is not an origin: scheme://host[:port] as a browser"},
      {{"--cors-origins", "https://lab.example:443"}, {}, "'https://lab.example:443' is not an origin"},
      {{"--cors-origins", "http://:80"}, {}, "'http://:80' is not an origin"},
      {{"--cors-origins", "http://a:b:c"}, {}, "'http://a:b:c' is not an origin"},
      {{"--cors-origins", "http://x:99999"}, {}, "'http://x:99999' is not an origin"},
      {{"--cors-origins", "ftp://lab.example"}, {}, "'ftp://lab.example' is not an origin"},
      {{"--cors-origins", "https://a.example,,https://b.example"}, {}, "'' is not an origin"},
      {{"--cors-origins", "*,https://a.example"}, {}, "* allows every origin; give it alone"},
  };
  for (const auto& c : cases) {
    Result<ServeConfig> r = ParseServeConfig(c.args, Env(c.env));
    ASSERT_FALSE(r.ok()) << c.expected;
    EXPECT_NE(r.status().message().find(c.expected), std::string::npos) << r.status().message();
  }
}

}  // namespace
}  // namespace imucal
