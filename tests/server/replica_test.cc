// Two imucald replicas over one store (two services, each with its own store
// instance, as two processes would have): what one stores, the other serves; a
// release or a key revocation through one reaches the other's caches within 100 ms.
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::SimulatedRunFiles;
using namespace std::chrono_literals;

class ReplicaTest : public testing::ServiceTest {
 protected:
  void StartSecond() {
    Result<std::unique_ptr<Store>> store = OpenStore(db_path_, {});
    ASSERT_TRUE(store.ok()) << store.status().message();
    second_store_ = std::move(store.value());
    second_ = std::make_unique<Service>(*second_store_, config_);
    Result<int> port = second_->Bind();
    ASSERT_TRUE(port.ok()) << port.status().message();
    second_port_ = *port;
    second_thread_ = std::thread([this] { second_->Run(); });
    for (int i = 0; i < 200 && !second_->running(); ++i) std::this_thread::sleep_for(5ms);
    ASSERT_TRUE(second_->running());
  }
  void TearDown() override {
    if (second_) {
      second_->Stop();
      second_thread_.join();
      second_.reset();
      second_store_.reset();
    }
    ServiceTest::TearDown();
  }
  httplib::Result SecondGet(const std::string& path, const std::string& key) {
    httplib::Client c("127.0.0.1", second_port_);
    c.set_read_timeout(60);
    return c.Get(path.c_str(), Auth(key));
  }
  // The second replica's answer to `path` once `done` holds for it, polled for up
  // to 100 ms: a bound that detects a missed change, not a measure of the delay
  // (bench/replicas.sh measures it).
  httplib::Result SecondOnce(const std::string& path, const std::string& key,
                             const std::function<bool(const httplib::Result&)>& done) {
    const auto deadline = std::chrono::steady_clock::now() + 100ms;
    httplib::Result r = SecondGet(path, key);
    while (!done(r) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(2ms);
      r = SecondGet(path, key);
    }
    return r;
  }

  std::unique_ptr<Store> second_store_;
  std::unique_ptr<Service> second_;
  std::thread second_thread_;
  int second_port_ = 0;
};

TEST_F(ReplicaTest, WhatOneReplicaStoresTheOtherServes) {
  StartService();
  ASSERT_NO_FATAL_FAILURE(StartSecond());
  for (int seed = 1; seed <= 2; ++seed) {
    httplib::Result r = Upload("SIM00001", SimulatedRunFiles(seed),
                               {{"recorded_at", "2024-01-0" + std::to_string(seed) + "T00:00:00Z"}});
    ASSERT_EQ(r->status, 201) << r->body;
  }
  httplib::Result lookup = SecondGet("/v1/devices/SIM00001/calibration", reader_);
  ASSERT_EQ(lookup->status, 200) << lookup->body;
  EXPECT_EQ(Json(lookup)["run_id"], "2");
  EXPECT_EQ(Json(SecondGet("/v1/devices/SIM00001/runs", reader_))["runs"].size(), 2u);
  EXPECT_EQ(Json(SecondGet("/v1/devices/SIM00001/drift", reader_))["differences"].size(), 1u);
  // The same upload through the other replica is the stored run.
  httplib::Client c("127.0.0.1", second_port_);
  httplib::MultipartFormDataItems items;
  for (const auto& [name, content] : SimulatedRunFiles(1).files) items.push_back({"r", content, name, ""});
  items.push_back({"recorded_at", "2024-01-01T00:00:00Z", "", ""});
  httplib::Result again = c.Post("/v1/devices/SIM00001/runs", Auth(writer_), items);
  EXPECT_EQ(again->status, 200) << again->body;
}

TEST_F(ReplicaTest, AReleaseThroughOneReplicaIsServedByTheOtherWithin100ms) {
  StartService();
  ASSERT_NO_FATAL_FAILURE(StartSecond());
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1), {{"recorded_at", "2024-01-01T00:00:00Z"}})->status, 201);
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(2), {{"recorded_at", "2024-01-02T00:00:00Z"}})->status, 201);
  // The second replica caches the lookup: the latest run.
  for (int i = 0; i < 3; ++i) ASSERT_EQ(Json(SecondGet("/v1/devices/SIM00001/calibration", reader_))["run_id"], "2");
  ASSERT_EQ(PostJson("/v1/devices/SIM00001/runs/1/release", "", admin_)->status, 200);
  httplib::Result r = SecondOnce("/v1/devices/SIM00001/calibration", reader_,
                                 [](const httplib::Result& x) { return Json(x)["run_id"] == "1"; });
  EXPECT_EQ(Json(r)["run_id"], "1");
  EXPECT_EQ(Json(r)["source"], "released");
}

TEST_F(ReplicaTest, AKeyRevokedThroughOneReplicaIsRefusedByTheOther) {
  StartService();
  ASSERT_NO_FATAL_FAILURE(StartSecond());
  ASSERT_EQ(SecondGet("/v1/devices", reader_)->status, 200);  // the key is cached there
  ASSERT_TRUE(store_->RevokeKey(ParseKeyToken(reader_)->key_id, 1.8e9).ok());
  httplib::Result r = SecondOnce("/v1/devices", reader_,
                                 [](const httplib::Result& x) { return x->status == 401; });
  EXPECT_EQ(r->status, 401);
  EXPECT_NE(Json(r)["detail"].get<std::string>().find("revoked"), std::string::npos);
}

}  // namespace
}  // namespace imucal
