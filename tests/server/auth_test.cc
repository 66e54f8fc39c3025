// Keys and scopes: 401 without a valid key, 403 without the scope, revocation,
// anonymous reads only when enabled.
#include <gtest/gtest.h>

#include "http/auth.h"
#include "http/edge_status.h"
#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;

// The service's store, counting the key lookups that reach it.
class CountingKeys : public KeyStore {
 public:
  explicit CountingKeys(Store& store) : store_(store) {}
  Result<std::optional<ApiKey>> FindKey(const std::string& key_id) override {
    ++finds;
    return store_.FindKey(key_id);
  }
  Status AddKey(const ApiKey& key) override { return store_.AddKey(key); }
  Result<std::vector<ApiKey>> ListKeys() override { return store_.ListKeys(); }
  Status RevokeKey(const std::string& key_id, double now_unix_s) override {
    return store_.RevokeKey(key_id, now_unix_s);
  }
  int finds = 0;

 private:
  Store& store_;
};

TEST_F(ServiceTest, NoKeyIs401WithWwwAuthenticate) {
  StartService();
  for (const char* path : {"/v1/devices", "/v1/devices/SIM00001/calibration"}) {
    httplib::Result r = Get(path, "");
    ASSERT_EQ(r->status, 401) << path;
    EXPECT_EQ(r->get_header_value("WWW-Authenticate"), "Bearer realm=\"imucal\"");
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/problem+json");
    EXPECT_NE(Json(r)["detail"].get<std::string>().find("needs an API key with scope read"),
              std::string::npos);
  }
  httplib::Result upload = Client().Post("/v1/devices/SIM00001/runs", "{}", "application/json");
  EXPECT_EQ(upload->status, 401);
}

TEST_F(ServiceTest, MalformedOrUnknownKeysAre401) {
  StartService();
  for (const std::string& header :
       {std::string("Basic dXNlcjpwYXNz"), std::string("Bearer nonsense"),
        "Bearer imk_000000000000_" + std::string(64, 'a'),
        "Bearer " + reader_.substr(0, reader_.size() - 1) + (reader_.back() == 'a' ? "b" : "a")}) {
    httplib::Result r = Client().Get("/v1/devices", {{"Authorization", header}});
    EXPECT_EQ(r->status, 401) << header;
    EXPECT_NE(r->get_header_value("WWW-Authenticate").find("invalid_token"), std::string::npos);
  }
}

TEST_F(ServiceTest, AReadKeyCannotUploadOrReleaseAndAWriteKeyCannotRelease) {
  StartService();
  httplib::Result upload = Upload("SIM00001", SimulatedRunFiles(1), {}, reader_);
  ASSERT_EQ(upload->status, 403) << upload->body;
  EXPECT_NE(Json(upload)["detail"].get<std::string>().find("has scope read; this request needs "
                                                           "write"),
            std::string::npos);
  EXPECT_EQ(StoredRuns(), 0);
  const std::string run_id = Json(Upload("SIM00001", SimulatedRunFiles(1)))["run_id"];
  for (const std::string& key : {reader_, writer_}) {
    httplib::Result r = PostJson("/v1/devices/SIM00001/runs/" + run_id + "/release", "", key);
    EXPECT_EQ(r->status, 403);
    EXPECT_NE(Json(r)["detail"].get<std::string>().find("needs admin"), std::string::npos);
  }
  EXPECT_EQ(Get("/v1/devices/SIM00001/runs/" + run_id, reader_)->status, 200);
}

TEST_F(ServiceTest, RevokedKeysStopWorking) {
  StartService();
  ASSERT_EQ(Get("/v1/devices", reader_)->status, 200);
  const std::string key_id = ParseKeyToken(reader_)->key_id;
  ASSERT_TRUE(service_->store().RevokeKey(key_id, 1.8e9).ok());
  httplib::Result r = Get("/v1/devices", reader_);
  EXPECT_EQ(r->status, 401);
  EXPECT_NE(Json(r)["detail"].get<std::string>().find("revoked"), std::string::npos);
}

// A refused key with an unknown id costs a store read only the first time at a
// version, as a known id with a wrong secret costs none: the refusals take the
// same work, and their time does not tell which ids exist.
TEST_F(ServiceTest, AnUnknownKeyIdIsReadFromTheStoreOncePerVersion) {
  StartService();
  Store& store = service_->store();
  CountingKeys keys(store);
  imucal::Auth auth(keys, false);
  const std::string secret(64, 'a');
  const std::string unknown = "Bearer imk_0123456789ab_" + secret;
  const std::int64_t version = *store.ChangeVersion();
  for (int i = 0; i < 3; ++i) {
    Result<std::string> r = auth.Authorize(unknown, Scope::kRead, true, version);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), edge::kUnauthenticated);
  }
  EXPECT_EQ(keys.finds, 1);
  const std::optional<Result<std::string>> from_memory =
      auth.AuthorizeFromMemory(unknown, Scope::kRead, true, version);
  ASSERT_TRUE(from_memory.has_value());
  EXPECT_EQ(from_memory->status().code(), edge::kUnauthenticated);
  // Once a key with that id exists, the store is asked again and the key works.
  ASSERT_TRUE(store.AddKey({.key_id = "0123456789ab", .name = "later", .scope = Scope::kRead,
                            .secret_sha256 = Sha256Hex(secret), .created_at_unix_s = 1.8e9,
                            .revoked_at_unix_s = std::nullopt})
                  .ok());
  Result<std::string> later = auth.Authorize(unknown, Scope::kRead, true, *store.ChangeVersion());
  ASSERT_TRUE(later.ok()) << later.status().message();
  EXPECT_EQ(*later, "0123456789ab");
  EXPECT_EQ(keys.finds, 2);
}

TEST_F(ServiceTest, AnonymousReadsOnlyWhenEnabled) {
  StartService();
  EXPECT_EQ(Get("/v1/devices", "")->status, 401);
  StopService();
  config_.anonymous_read = true;
  StartService();
  EXPECT_EQ(Get("/v1/devices", "")->status, 200);
  // Writes still need a key.
  EXPECT_EQ(Upload("SIM00001", SimulatedRunFiles(1), {}, "none")->status, 401);
  httplib::MultipartFormDataItems items;
  for (const auto& [name, content] : SimulatedRunFiles(1).files) {
    items.push_back({"f", content, name, "text/plain"});
  }
  EXPECT_EQ(Client().Post("/v1/devices/SIM00001/runs", items)->status, 401);
  EXPECT_EQ(StoredRuns(), 0);
}

}  // namespace
}  // namespace imucal
