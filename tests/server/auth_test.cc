// Keys and scopes: 401 without a valid key, 403 without the scope, revocation,
// anonymous reads only when enabled.
#include <gtest/gtest.h>

#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;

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
