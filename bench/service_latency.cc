// Latency of the service on loopback: six-position uploads (six 60 s, 100 Hz
// files, each run new) end to end, and calibration lookups on one keep-alive
// connection. Prints medians and p99. Usage:
//   service_latency --server http://127.0.0.1:PORT --key KEY [--uploads N] [--lookups N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/simulator.h"
#include "core/xsens_writer.h"
#include "http/http.h"

namespace {

double Percentile(std::vector<double> ms, double p) {
  std::sort(ms.begin(), ms.end());
  return ms[std::min(ms.size() - 1, static_cast<std::size_t>(p * (ms.size() - 1) + 0.5))];
}

int Usage() {
  std::fprintf(stderr, "usage: service_latency --server URL --key KEY [--uploads N] [--lookups N]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string server, key;
  int uploads = 20, lookups = 2000;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--server") server = argv[i + 1];
    else if (flag == "--key") key = argv[i + 1];
    else if (flag == "--uploads") uploads = std::atoi(argv[i + 1]);
    else if (flag == "--lookups") lookups = std::atoi(argv[i + 1]);
    else return Usage();
  }
  if (server.empty() || key.empty() || uploads < 1 || lookups < 1) return Usage();
  const httplib::Headers auth = {{"Authorization", "Bearer " + key}};
  httplib::Client client(server);
  client.set_keep_alive(true);
  client.set_tcp_nodelay(true);
  client.set_read_timeout(60);

  std::vector<double> upload_ms;
  for (int u = 0; u < uploads; ++u) {
    imucal::SixPositionSimulation sim;
    sim.seed = 1000 + u;
    sim.seconds = 60;
    sim.rate_hz = 100;
    httplib::MultipartFormDataItems items;
    int i = 0;
    for (const auto& pose : imucal::SimulateSixPosition(
             imucal::RandomErrorModel(imucal::ImuGrade::kMems, sim.seed), sim)) {
      items.push_back({"recording", imucal::WriteXsensText(pose.table, {}),
                       "pose" + std::to_string(i++) + ".txt", "text/plain"});
    }
    const auto start = std::chrono::steady_clock::now();
    const httplib::Result r = client.Post("/v1/devices/SIM00001/runs", auth, items);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!r || r->status != 201) {
      std::fprintf(stderr, "upload %d failed: %s\n", u, r ? r->body.c_str() : "no response");
      return 1;
    }
    upload_ms.push_back(ms);
  }
  std::vector<double> lookup_ms;
  for (int l = 0; l < lookups; ++l) {
    const auto start = std::chrono::steady_clock::now();
    const httplib::Result r = client.Get("/v1/devices/SIM00001/calibration", auth);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!r || r->status != 200) {
      std::fprintf(stderr, "lookup %d failed\n", l);
      return 1;
    }
    lookup_ms.push_back(ms);
  }
  std::printf("upload (6 x 60 s at 100 Hz, %d runs): median %.1f ms, p99 %.1f ms\n", uploads,
              Percentile(upload_ms, 0.5), Percentile(upload_ms, 0.99));
  std::printf("calibration lookup (%d, keep-alive): median %.3f ms, p99 %.3f ms\n", lookups,
              Percentile(lookup_ms, 0.5), Percentile(lookup_ms, 0.99));
  return 0;
}
