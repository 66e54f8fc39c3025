// Load on a running imucald, on loopback, bounded in time:
//   service_load idle --server URL --key KEY --connections N
//       holds N idle keep-alive connections, then times lookups on new connections;
//   service_load mixed --server URL --key KEY --seconds S --uploaders U --readers R
//                      [--first-seed N]
//       U threads upload new simulated runs (seeds from N) while R threads look up,
//       for S seconds;
//       prints the status counts and writes each answered upload's run id and
//       content hash to stdout as "stored <run_id> <sha256>" lines (for crash checks);
//   service_load uploads --server URL --key KEY --clients C --runs-each N [--first-seed N]
//       C threads each upload N new runs (made before the clock starts, 20 s
//       recordings): uploads per second, median and p99 of each upload's answer;
//   service_load propagation --server URL --other URL --key KEY --rounds N
//       uploads N new runs of one device through --server; after each 201, polls the
//       lookup on --other until it serves that run: median and max of the delay.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/simulator.h"
#include "core/xsens_writer.h"
#include "http/http.h"

namespace {

using Clock = std::chrono::steady_clock;

std::string Flag(int argc, char** argv, const char* name, const char* fallback) {
  for (int i = 2; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == name) return argv[i + 1];
  }
  return fallback;
}

int Port(const std::string& server) { return std::atoi(server.substr(server.rfind(':') + 1).c_str()); }

httplib::MultipartFormDataItems RunFiles(std::uint64_t seed, double seconds = 60,
                                         const std::string& device = "SIM00001") {
  imucal::SixPositionSimulation sim;
  sim.seed = seed;
  sim.seconds = seconds;
  sim.device_id = device;
  httplib::MultipartFormDataItems items;
  int i = 0;
  for (const auto& pose : imucal::SimulateSixPosition(
           imucal::RandomErrorModel(imucal::ImuGrade::kMems, seed), sim)) {
    items.push_back({"recording", imucal::WriteXsensText(pose.table, {}),
                     "pose" + std::to_string(i++) + ".txt", "text/plain"});
  }
  return items;
}

int Idle(const std::string& server, const std::string& key, int connections) {
  std::vector<int> held;
  const std::string request = "GET /livez HTTP/1.1\r\nHost: x\r\n\r\n";
  for (int i = 0; i < connections; ++i) {
    const int s = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(Port(server)));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    if (::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return 1;
    ::send(s, request.data(), request.size(), MSG_NOSIGNAL);
    char buf[512];
    if (::recv(s, buf, sizeof buf, 0) <= 0) return 1;
    held.push_back(s);
  }
  std::vector<double> ms;
  for (int i = 0; i < 20; ++i) {
    httplib::Client c(server);
    c.set_read_timeout(10);
    const auto start = Clock::now();
    const httplib::Result r = c.Get("/v1/devices/SIM00001/calibration",
                                    {{"Authorization", "Bearer " + key}});
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    if (!r || r->status != 200) return 1;
  }
  std::sort(ms.begin(), ms.end());
  std::printf("with %d idle keep-alive connections: lookup on a new connection median %.2f ms, "
              "max %.2f ms (20 lookups)\n",
              connections, ms[ms.size() / 2], ms.back());
  for (int s : held) ::close(s);
  return 0;
}

int Mixed(const std::string& server, const std::string& key, double seconds, int uploaders,
          int readers, std::uint64_t first_seed) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  std::mutex mutex;
  std::map<int, long> statuses;
  std::atomic<long> uploads{0}, lookups{0}, failures{0};
  std::vector<std::thread> threads;
  for (int u = 0; u < uploaders; ++u) {
    threads.emplace_back([&, u] {
      httplib::Client c(server);
      c.set_read_timeout(60);
      for (std::uint64_t n = 0; Clock::now() < end; ++n) {
        const httplib::Result r = c.Post("/v1/devices/SIM00001/runs",
                                         {{"Authorization", "Bearer " + key}},
                                         RunFiles(first_seed + 100000 * u + n));
        std::lock_guard<std::mutex> lock(mutex);
        if (!r) {
          ++failures;
          continue;
        }
        ++statuses[r->status];
        ++uploads;
        if (r->status == 201) {
          const nlohmann::json j = nlohmann::json::parse(r->body, nullptr, false);
          std::printf("stored %s %s\n", j.value("run_id", "?").c_str(),
                      j.value("content_sha256", "?").c_str());
          std::fflush(stdout);
        }
      }
    });
  }
  for (int r = 0; r < readers; ++r) {
    threads.emplace_back([&] {
      httplib::Client c(server);
      c.set_read_timeout(10);
      while (Clock::now() < end) {
        const httplib::Result res = c.Get("/v1/devices/SIM00001/calibration",
                                          {{"Authorization", "Bearer " + key}});
        std::lock_guard<std::mutex> lock(mutex);
        if (!res) {
          ++failures;
          continue;
        }
        ++statuses[res->status];
        ++lookups;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  std::fprintf(stderr, "mixed load, %.0f s: %ld uploads, %ld lookups, %ld without an answer;",
               seconds, uploads.load(), lookups.load(), failures.load());
  for (const auto& [status, n] : statuses) std::fprintf(stderr, " %d: %ld", status, n);
  std::fprintf(stderr, "\n");
  for (const auto& [status, n] : statuses) {
    if (status >= 500) return 1;
  }
  return 0;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

int Uploads(const std::string& server, const std::string& key, int clients, int runs_each,
            std::uint64_t first_seed) {
  std::vector<std::vector<httplib::MultipartFormDataItems>> runs(static_cast<std::size_t>(clients));
  for (int c = 0; c < clients; ++c) {
    for (int i = 0; i < runs_each; ++i) {
      runs[static_cast<std::size_t>(c)].push_back(
          RunFiles(first_seed + 100000 * static_cast<std::uint64_t>(c) + static_cast<std::uint64_t>(i), 20));
    }
  }
  std::mutex mutex;
  std::vector<double> ms;
  std::map<int, long> statuses;
  std::vector<std::thread> threads;
  const auto start = Clock::now();
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      httplib::Client client(server);
      client.set_read_timeout(120);
      for (const auto& items : runs[static_cast<std::size_t>(c)]) {
        const auto sent = Clock::now();
        const httplib::Result r = client.Post("/v1/devices/SIM00001/runs", {{"Authorization", "Bearer " + key}}, items);
        const double took = std::chrono::duration<double, std::milli>(Clock::now() - sent).count();
        std::lock_guard<std::mutex> lock(mutex);
        ++statuses[r ? r->status : 0];
        if (r && r->status == 201) ms.push_back(took);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("%zu uploads in %.1f s: %.1f uploads/s; answer median %.1f ms, p99 %.1f ms;",
              ms.size(), seconds, static_cast<double>(ms.size()) / seconds, Percentile(ms, 0.5),
              Percentile(ms, 0.99));
  for (const auto& [status, n] : statuses) std::printf(" %d: %ld", status, n);
  std::printf("\n");
  return statuses.size() == 1 && statuses.count(201) ? 0 : 1;
}

int Propagation(const std::string& server, const std::string& other, const std::string& key, int rounds) {
  std::vector<httplib::MultipartFormDataItems> runs;
  for (int i = 0; i < rounds; ++i) runs.push_back(RunFiles(7000000 + static_cast<std::uint64_t>(i), 5, "PROPAGATE"));
  httplib::Client writer(server), reader(other);
  const httplib::Headers auth = {{"Authorization", "Bearer " + key}};
  std::vector<double> ms;
  for (const auto& items : runs) {
    const httplib::Result r = writer.Post("/v1/devices/PROPAGATE/runs", auth, items);
    if (!r || r->status != 201) return 1;
    const auto stored = Clock::now();
    const std::string run_id = nlohmann::json::parse(r->body)["run_id"];
    for (;;) {
      const httplib::Result l = reader.Get("/v1/devices/PROPAGATE/calibration", auth);
      if (l && l->status == 200 && nlohmann::json::parse(l->body)["run_id"] == run_id) break;
      if (Clock::now() - stored > std::chrono::seconds(5)) return 1;
    }
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - stored).count());
  }
  std::printf("a new run reaches the other replica's lookup: median %.2f ms, max %.2f ms (%d changes)\n",
              Percentile(ms, 0.5), Percentile(ms, 1.0), rounds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: service_load idle|mixed|uploads|propagation --server URL --key KEY ...\n");
    return 2;
  }
  const std::string mode = argv[1];
  const std::string server = Flag(argc, argv, "--server", "");
  const std::string key = Flag(argc, argv, "--key", "");
  if (server.empty() || key.empty()) return 2;
  if (mode == "idle") return Idle(server, key, std::atoi(Flag(argc, argv, "--connections", "200").c_str()));
  if (mode == "uploads") {
    return Uploads(server, key, std::atoi(Flag(argc, argv, "--clients", "8").c_str()),
                   std::atoi(Flag(argc, argv, "--runs-each", "10").c_str()),
                   std::strtoull(Flag(argc, argv, "--first-seed", "500000").c_str(), nullptr, 10));
  }
  if (mode == "propagation") {
    return Propagation(server, Flag(argc, argv, "--other", ""), key,
                       std::atoi(Flag(argc, argv, "--rounds", "50").c_str()));
  }
  if (mode == "mixed") {
    return Mixed(server, key, std::atof(Flag(argc, argv, "--seconds", "60").c_str()),
                 std::atoi(Flag(argc, argv, "--uploaders", "8").c_str()),
                 std::atoi(Flag(argc, argv, "--readers", "4").c_str()),
                 std::strtoull(Flag(argc, argv, "--first-seed", "100000").c_str(), nullptr, 10));
  }
  return 2;
}
