// A real imucald service on a free loopback port over a real store (an SQLite file,
// or a PostgreSQL database: tests/server/test_store.h), and simulated six-position
// runs to send it.
#pragma once

#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/simulator.h"
#include "core/xsens_writer.h"
#include "http/keys.h"
#include "server/open_store.h"
#include "server/service.h"
#include "tests/server/test_store.h"

namespace imucal::testing {

// Six Xsens text exports of one simulated run.
struct RunFiles {
  std::vector<std::pair<std::string, std::string>> files;  // name, content
};

// A six-position run of the IMU `imu`, its noise drawn from `seed`.
inline RunFiles SimulatedRunFilesOf(const ImuErrorModel& imu, std::uint64_t seed,
                                    const std::string& device = "SIM00001", double seconds = 20) {
  SixPositionSimulation sim;
  sim.seed = seed;
  sim.seconds = seconds;
  sim.device_id = device;
  RunFiles run;
  int i = 0;
  for (const SimulatedPose& p : SimulateSixPosition(imu, sim)) {
    run.files.push_back({"pose" + std::to_string(i++) + ".txt", WriteXsensText(p.table, {})});
  }
  return run;
}

// A six-position run of a MEMS IMU whose errors, like its noise, come from `seed`.
inline RunFiles SimulatedRunFiles(std::uint64_t seed, const std::string& device = "SIM00001",
                                  double seconds = 20) {
  return SimulatedRunFilesOf(RandomErrorModel(ImuGrade::kMems, seed), seed, device, seconds);
}

// A rate-table session of the IMU `imu` at 50 Hz, steps of about 12 s about +x,
// +y and +z, and its manifest; the files' headers name `product_code`.
struct RateTableSessionFiles {
  RunFiles files;
  nlohmann::json manifest = nlohmann::json::array();
  ImuErrorModel imu;
};
inline RateTableSessionFiles RateTableSessionOf(const ImuErrorModel& imu, std::uint64_t seed,
                                                const std::string& device = "SIM00001",
                                                const std::string& product_code = "") {
  RateTableSessionFiles s;
  s.imu = imu;
  RateTableSimulation sim;
  sim.seconds = 12;
  sim.rate_hz = 50;
  sim.seed = seed;
  sim.device_id = device;
  int i = 0;
  for (SimulatedRateStep& step : SimulateRateTable(imu, sim)) {
    const std::string name = "step" + std::to_string(i++) + ".txt";
    if (!product_code.empty()) step.table.product_code = product_code;
    s.files.files.push_back({name, WriteXsensText(step.table, {})});
    s.manifest.push_back({{"file", name}, {"axis", Name(step.axis)}, {"rate_deg_s", step.rate_deg_s}});
  }
  return s;
}
inline RateTableSessionFiles RateTableSession(std::uint64_t seed) {
  return RateTableSessionOf(RandomErrorModel(ImuGrade::kMems, seed), seed);
}

class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("imucal_service_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    db_path_ = TestDb(dir_);
    config_.port = 0;
    config_.max_upload_mb = 8;
    config_.access_log = [this](const std::string& line) {
      std::lock_guard<std::mutex> lock(log_mutex_);
      access_log_.push_back(line);
    };
  }

  void TearDown() override {
    StopService();
    std::filesystem::remove_all(dir_);
  }

  // Starts the service on the current config over the database at db_path_; keys
  // are made on first start.
  void StartService() {
    Result<std::unique_ptr<Store>> store = OpenStore(db_path_, {});
    ASSERT_TRUE(store.ok()) << store.status().message();
    store_ = std::move(store.value());
    service_ = std::make_unique<Service>(*store_, config_);
    Result<int> port = service_->Bind();
    ASSERT_TRUE(port.ok()) << port.status().message();
    port_ = *port;
    thread_ = std::thread([this] { service_->Run(); });
    for (int i = 0; i < 200 && !service_->running(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ASSERT_TRUE(service_->running());
    if (admin_.empty()) {
      ASSERT_NO_FATAL_FAILURE(AddKey(Scope::kAdmin, &admin_));
      ASSERT_NO_FATAL_FAILURE(AddKey(Scope::kWrite, &writer_));
      ASSERT_NO_FATAL_FAILURE(AddKey(Scope::kRead, &reader_));
    }
  }

  void StopService() {
    if (!service_) return;
    service_->Stop();
    thread_.join();
    service_.reset();
    store_.reset();
  }

  void AddKey(Scope scope, std::string* token) {
    Result<GeneratedKey> key = GenerateKey(scope, "test", 1.7e9);
    ASSERT_TRUE(key.ok()) << key.status().message();
    const Status added = service_->store().AddKey(key->record);
    ASSERT_TRUE(added.ok()) << added.message();
    *token = key->token;
  }

  httplib::Client Client() {
    httplib::Client c("127.0.0.1", port_);
    c.set_connection_timeout(5);
    c.set_read_timeout(300);  // a multi-position calibration under ThreadSanitizer: > 30 s
    return c;
  }

  static httplib::Headers Auth(const std::string& key) {
    return key.empty() ? httplib::Headers{} : httplib::Headers{{"Authorization", "Bearer " + key}};
  }

  httplib::Result Upload(const std::string& serial, const RunFiles& run,
                         const std::vector<std::pair<std::string, std::string>>& fields = {},
                         const std::string& key = "") {
    httplib::MultipartFormDataItems items;
    for (const auto& [name, content] : run.files) {
      items.push_back({"recording", content, name, "text/plain"});
    }
    for (const auto& [name, value] : fields) items.push_back({name, value, "", ""});
    return Client().Post(("/v1/devices/" + serial + "/runs").c_str(),
                         Auth(key.empty() ? writer_ : key), items);
  }

  httplib::Result Get(const std::string& path, const std::string& key) {
    return Client().Get(path.c_str(), Auth(key));
  }

  httplib::Result PostJson(const std::string& path, const std::string& body,
                           const std::string& key) {
    return Client().Post(path.c_str(), Auth(key), body, "application/json");
  }

  // /readyz's status once it has changed to `status`, or what it last said within
  // 5 s (the answer is kept for a second).
  int ReadyzBecomes(int status) {
    int last = 0;
    for (int i = 0; i < 50 && last != status; ++i) {
      last = Client().Get("/readyz")->status;
      if (last != status) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return last;
  }

  // -1, and a failure, when the store cannot count.
  std::int64_t StoredRuns() {
    Result<TableCounts> counts = service_->store().Counts();
    if (!counts.ok()) {
      ADD_FAILURE() << counts.status().message();
      return -1;
    }
    return counts->runs;
  }

  static nlohmann::json Json(const httplib::Result& r) {
    return nlohmann::json::parse(r->body, nullptr, false);
  }

  std::filesystem::path dir_;
  std::string db_path_;
  ServiceConfig config_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<Service> service_;
  std::thread thread_;
  int port_ = 0;
  std::string admin_, writer_, reader_;
  std::mutex log_mutex_;
  std::vector<std::string> access_log_;
};

}  // namespace imucal::testing
