// Two imucald processes over one PostgreSQL server of the test's own, behind
// haproxy with deploy/haproxy/haproxy.cfg, under eight concurrent uploaders and a
// client polling a lookup, while one replica is killed (SIGKILL) or PostgreSQL
// crashes and comes back. Every upload answered 201 must be stored whole, no
// request may be answered 500, lookups must keep answering 200, and the replicas
// must serve again without being restarted.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "tests/file_helpers.h"
#include "tests/server/raw_connection.h"
#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using imucal::testing::RunFiles;
using imucal::testing::SimulatedRunFiles;
using imucal::testing::Slurp;
using imucal::testing::UnusedPort;

constexpr int kUploaders = 8;
constexpr int kMaxRunsEach = 200;  // a bound, should the fault never end

std::string Trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// A child process, its stderr in `log`, killed when the test ends.
pid_t Spawn(const std::vector<std::string>& argv, const std::vector<std::string>& env,
            const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::freopen(log.c_str(), "w", stderr);
    for (const std::string& e : env) ::putenv(const_cast<char*>(e.c_str()));
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::_Exit(127);
  }
  return pid;
}

struct Upload {
  std::string device;
  RunFiles run;
  std::string run_id;  // of the 201 (or 200) that acknowledged it
};

class FleetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("imucal_fleet_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_EQ(Postgres("start"), 0) << "tests/server/test_postgres.sh start failed";
    const std::string base = Trimmed(Slurp((dir_ / "pg" / "uri").string()));
    db_ = imucal::testing::NewPostgresDatabase(base, "fleet");
    const std::string keys = (dir_ / "key").string();
    ASSERT_EQ(std::system((std::string(IMUCALD) + " keys add --db '" + db_ +
                           "' --scope admin >" + keys + " 2>/dev/null")
                              .c_str()),
              0);
    key_ = Trimmed(Slurp(keys));
    for (int i = 0; i < 2; ++i) {
      ports_[i] = UnusedPort();
      const std::string log = (dir_ / ("replica" + std::to_string(i) + ".log")).string();
      replicas_[i] = Spawn({IMUCALD, "serve", "--db", db_, "--listen",
                            "127.0.0.1:" + std::to_string(ports_[i])},
                           {}, log);
      ASSERT_NO_FATAL_FAILURE(WaitFor("replica " + std::to_string(i), [&] {
        return Slurp(log).find("\"serving\"") != std::string::npos;
      }));
    }
    lb_port_ = UnusedPort();
    const std::string cfg = std::string(IMUCAL_SOURCE_DIR) + "/deploy/haproxy/haproxy.cfg";
    balancer_ = Spawn({"haproxy", "-db", "-f", cfg},
                      {"IMUCAL_LB_LISTEN=127.0.0.1:" + std::to_string(lb_port_),
                       "IMUCALD_A=127.0.0.1:" + std::to_string(ports_[0]),
                       "IMUCALD_B=127.0.0.1:" + std::to_string(ports_[1]),
                       "PATH=/usr/sbin:/usr/bin:/sbin:/bin"},
                      (dir_ / "haproxy.log").string());
    ASSERT_NO_FATAL_FAILURE(WaitFor("haproxy, both replicas ready", [&] {
      httplib::Result r = Lb().Get("/readyz");
      return r && r->status == 200 && BothReady();
    }));
  }

  void TearDown() override {
    for (pid_t pid : {replicas_[0], replicas_[1], balancer_}) {
      if (pid > 0) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, nullptr, 0);
      }
    }
    // A failure says what the replicas logged of it: a 500's cause is only there.
    if (HasFailure()) {
      for (int i = 0; i < 2; ++i) {
        std::istringstream log(Slurp((dir_ / ("replica" + std::to_string(i) + ".log")).string()));
        for (std::string line; std::getline(log, line);) {
          if (line.find("\"level\":\"error\"") != std::string::npos) {
            std::cerr << "replica " << i << ": " << line << "\n";
          }
        }
      }
    }
    Postgres("stop");
    fs::remove_all(dir_);
  }

  int Postgres(const std::string& command) {
    return std::system(("bash " + std::string(IMUCAL_SOURCE_DIR) + "/tests/server/test_postgres.sh " +
                        command + " " + (dir_ / "pg").string() + " >/dev/null")
                           .c_str());
  }

  // Polls `done` for up to 20 s.
  void WaitFor(const std::string& what, const std::function<bool()>& done) {
    for (int i = 0; i < 400; ++i) {
      if (done()) return;
      std::this_thread::sleep_for(50ms);
    }
    FAIL() << "timed out waiting for " << what << "; haproxy: " << Slurp((dir_ / "haproxy.log").string());
  }

  bool BothReady() {
    for (int port : ports_) {
      httplib::Client c("127.0.0.1", port);
      httplib::Result r = c.Get("/readyz");
      if (!r || r->status != 200) return false;
    }
    return true;
  }

  httplib::Client Lb() {
    httplib::Client c("127.0.0.1", lb_port_);
    c.set_connection_timeout(5);
    c.set_read_timeout(300);
    return c;
  }

  httplib::Headers Auth() const { return {{"Authorization", "Bearer " + key_}}; }

  // Sends `u` through the load balancer until it is acknowledged, as imucal upload
  // does: again after a 502, 503 (its Retry-After) or 504, or no answer. Every
  // status seen is counted.
  void Send(Upload& u) {
    httplib::MultipartFormDataItems items;
    for (const auto& [name, content] : u.run.files) items.push_back({"recording", content, name, "text/plain"});
    for (int attempt = 0; attempt < 200; ++attempt) {
      httplib::Result r = Lb().Post(("/v1/devices/" + u.device + "/runs").c_str(), Auth(), items);
      Count(r ? r->status : 0);
      if (r && (r->status == 201 || r->status == 200)) {
        u.run_id = nlohmann::json::parse(r->body)["run_id"];
        return;
      }
      if (r && r->status != 502 && r->status != 503 && r->status != 504) {
        ADD_FAILURE() << "upload answered " << r->status << ": " << r->body;
        return;
      }
      std::this_thread::sleep_for(r && r->has_header("Retry-After") ? 1000ms : 100ms);
    }
    ADD_FAILURE() << "upload of " << u.device << " never acknowledged";
  }

  void Count(int status) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++upload_statuses_[status];
  }

  // Eight clients uploading new runs (each client its device) while a client polls
  // the lookup of a device stored before, counting its answers; `fault` runs once
  // every client has had one upload acknowledged, and the clients go on until each
  // has had two more acknowledged after it. Every upload sent, acknowledged.
  std::vector<Upload> UploadAllWith(const std::function<void()>& fault) {
    Upload first{"FLEETLOOK", SimulatedRunFiles(1000, "FLEETLOOK", 5), ""};
    Send(first);
    std::vector<std::vector<Upload>> sent(kUploaders);
    std::atomic<int> started{0};
    std::atomic<bool> fault_over{false}, done{false};
    std::thread lookups([&] {
      httplib::Client c = Lb();
      while (!done) {
        httplib::Result r = c.Get("/v1/devices/FLEETLOOK/calibration", Auth());
        std::lock_guard<std::mutex> lock(mutex_);
        ++lookup_statuses_[r ? r->status : 0];
      }
    });
    std::vector<std::thread> clients;
    for (int c = 0; c < kUploaders; ++c) {
      clients.emplace_back([&, c] {
        const std::string device = "FLEET" + std::to_string(c);
        int after_fault = 0;
        for (int i = 0; i < kMaxRunsEach && after_fault < 2; ++i) {
          const bool over = fault_over;
          Upload& u = sent[static_cast<std::size_t>(c)].emplace_back(
              Upload{device, SimulatedRunFiles(static_cast<std::uint64_t>(c * 1000 + i + 1), device, 5), ""});
          Send(u);
          if (i == 0) ++started;
          if (over) ++after_fault;
        }
        EXPECT_EQ(after_fault, 2) << device << " sent " << kMaxRunsEach << " runs, not all after the fault";
      });
    }
    while (started < kUploaders) std::this_thread::sleep_for(5ms);
    fault();
    fault_over = true;
    for (std::thread& t : clients) t.join();
    done = true;
    lookups.join();
    std::vector<Upload> uploads = {first};
    for (const std::vector<Upload>& s : sent) uploads.insert(uploads.end(), s.begin(), s.end());
    return uploads;
  }

  // Every acknowledged upload is in the database with each of its files as sent,
  // once: read through a store of the test's own.
  void ExpectStoredWhole(const std::vector<Upload>& uploads) {
    Result<std::unique_ptr<Store>> store = OpenStore(db_, {});
    ASSERT_TRUE(store.ok()) << store.status().message();
    for (const Upload& u : uploads) {
      ASSERT_FALSE(u.run_id.empty()) << u.device << " was never acknowledged";
      Result<std::optional<StoredRun>> run = (*store)->GetRun(u.device, std::stoll(u.run_id));
      ASSERT_TRUE(run.ok() && *run) << u.device << " run " << u.run_id << " is not stored";
      EXPECT_FALSE((*run)->calibration_json.empty());
      for (const auto& [name, content] : u.run.files) {
        Result<std::optional<std::string>> stored =
            testing::StoredFile(**store, u.device, (*run)->run_id, name);
        ASSERT_TRUE(stored.ok() && *stored) << u.device << " " << name;
        EXPECT_EQ(**stored, content) << u.device << " " << name;
      }
    }
    Result<TableCounts> counts = (*store)->Counts();
    ASSERT_TRUE(counts.ok());
    EXPECT_EQ(counts->runs, static_cast<std::int64_t>(uploads.size())) << "a run stored twice";
  }

  void ExpectNoFiveHundreds() {
    std::lock_guard<std::mutex> lock(mutex_);
    EXPECT_EQ(upload_statuses_.count(500), 0u);
    ASSERT_GT(lookup_statuses_[200], 0);
    EXPECT_EQ(lookup_statuses_.size(), 1u) << "a lookup was answered other than 200, e.g. "
                                           << std::prev(lookup_statuses_.end())->first;
  }

  fs::path dir_;
  std::string db_, key_;
  int ports_[2] = {0, 0};
  int lb_port_ = 0;
  pid_t replicas_[2] = {-1, -1};
  pid_t balancer_ = -1;
  std::mutex mutex_;
  std::map<int, int> upload_statuses_, lookup_statuses_;
};

TEST_F(FleetTest, AReplicaKilledUnderLoadLosesNoAcknowledgedUploadAndLookupsGoOn) {
  const std::vector<Upload> uploads = UploadAllWith([&] {
    // It took its share: killed while the uploads go on around it.
    EXPECT_NE(Slurp((dir_ / "replica0.log").string()).find("\"status\":201"), std::string::npos);
    ::kill(replicas_[0], SIGKILL);
    ::waitpid(replicas_[0], nullptr, 0);
    replicas_[0] = -1;
  });
  ExpectStoredWhole(uploads);
  ExpectNoFiveHundreds();
}

TEST_F(FleetTest, ADatabaseCrashUnderLoadLosesNoAcknowledgedUploadAndNeedsNoRestart) {
  const std::vector<Upload> uploads = UploadAllWith([&] {
    ASSERT_EQ(Postgres("crash"), 0);
    // While it is down: not ready, with a Retry-After.
    httplib::Client replica("127.0.0.1", ports_[0]);
    httplib::Result ready = replica.Get("/readyz");
    for (int i = 0; i < 40 && ready && ready->status == 200; ++i) {
      std::this_thread::sleep_for(50ms);
      ready = replica.Get("/readyz");
    }
    ASSERT_TRUE(ready);
    EXPECT_EQ(ready->status, 503);
    EXPECT_TRUE(ready->has_header("Retry-After"));
    std::this_thread::sleep_for(1500ms);
    ASSERT_EQ(Postgres("resume"), 0);
  });
  ExpectStoredWhole(uploads);
  ExpectNoFiveHundreds();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    EXPECT_GT(upload_statuses_[503], 0) << "the crash met no upload";
  }
  for (pid_t pid : replicas_) EXPECT_EQ(::kill(pid, 0), 0) << "a replica exited";
  WaitFor("both replicas ready again", [&] { return BothReady(); });
}

}  // namespace
}  // namespace imucal
