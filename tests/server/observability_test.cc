// /metrics in Prometheus text format and the JSON-lines access log.
#include <chrono>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/raw_connection.h"
#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::RawConnection;
using imucal::testing::RunFiles;
using namespace std::chrono_literals;
using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;

TEST_F(ServiceTest, MetricsCountRequestsByRouteAndStatusWithoutDeviceLabels) {
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1))->status, 201);
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1))->status, 200);
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(Get("/v1/devices/SIM00001/calibration", reader_)->status, 200);
  }
  ASSERT_EQ(Get("/nowhere", reader_)->status, 404);
  RunFiles five = SimulatedRunFiles(2);
  five.files.pop_back();
  ASSERT_EQ(Upload("SIM00001", five)->status, 422);
  // Refused at admission, on routes they matched: no key (401), a read key on a
  // write route (403), a method the path does not have (405).
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(3), {}, "imk_000000000000_" + std::string(64, '0'))->status,
            401);
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(3), {}, reader_)->status, 403);
  ASSERT_EQ(Client().Delete("/v1/devices/SIM00001/calibration", Auth(reader_))->status, 405);

  // Three idle keep-alive connections, open while the metrics are scraped.
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 3; ++i) {
    idle.push_back(std::make_unique<RawConnection>(port_));
    ASSERT_TRUE(idle.back()->Send("GET /livez HTTP/1.1\r\nHost: x\r\n\r\n"));
    ASSERT_EQ(RawConnection::CompleteResponses(idle.back()->ReadResponses(1, 2s)), 1);
  }

  httplib::Result r = Client().Get("/metrics");  // scraped without a key
  ASSERT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  const std::string& m = r->body;
  for (const char* expected : {
           "imucal_http_requests_total{route=\"/v1/devices/{serial}/runs\",method=\"POST\","
           "status=\"201\"} 1\n",
           "imucal_http_requests_total{route=\"/v1/devices/{serial}/runs\",method=\"POST\","
           "status=\"200\"} 1\n",
           "imucal_http_requests_total{route=\"/v1/devices/{serial}/calibration\",method=\"GET\","
           "status=\"200\"} 3\n",
           "imucal_http_requests_total{route=\"unmatched\",method=\"GET\",status=\"404\"} 1\n",
           "imucal_http_requests_total{route=\"/v1/devices/{serial}/runs\",method=\"POST\","
           "status=\"401\"} 1\n",
           "imucal_http_requests_total{route=\"/v1/devices/{serial}/runs\",method=\"POST\","
           "status=\"403\"} 1\n",
           "imucal_http_requests_total{route=\"/v1/devices/{serial}/calibration\",method=\"DELETE\","
           "status=\"405\"} 1\n",
           "imucal_http_request_duration_seconds_count{route=\"/v1/devices/{serial}/calibration\","
           "method=\"GET\"} 3\n",
           "imucal_http_request_duration_seconds_bucket{route=\"/v1/devices/{serial}/calibration\","
           "method=\"GET\",le=\"+Inf\"} 3\n",
           "imucal_http_request_duration_seconds_count{route=\"/v1/devices/{serial}/runs\","
           "method=\"POST\"} 5\n",
           "imucal_uploads_total{result=\"created\"} 1\n",
           "imucal_uploads_total{result=\"duplicate\"} 1\n",
           // The five-file run (422) and the two refused keys.
           "imucal_uploads_total{result=\"refused\"} 3\n",
           "imucal_uploads_total{result=\"failed\"} 0\n",
           "imucal_calibration_failures_total 1\n",
           "# TYPE imucal_db_busy_waits_total counter\n",
           "# TYPE process_cpu_seconds_total counter\n",
           "# TYPE process_resident_memory_bytes gauge\n",
           "\nimucal_build_info{version=\"",
           "imucal_lookup_cache_evictions_total 0\n"}) {
    EXPECT_NE(m.find(expected), std::string::npos) << expected << "\n" << m;
  }
  EXPECT_EQ(m.find("SIM00001"), std::string::npos) << "a device in a label";
  // The process's figures are this process's (the service runs in the test's).
  const auto value = [&m](const std::string& name) {
    const std::size_t at = m.find("\n" + name + " ");
    return at == std::string::npos ? -1.0 : std::stod(m.substr(at + name.size() + 2));
  };
  EXPECT_GT(value("process_resident_memory_bytes"), 1e6);
  EXPECT_GE(value("process_open_fds"), 4);  // at least the idle connections
  EXPECT_GT(value("process_max_fds"), value("process_open_fds"));
  const double start = value("process_start_time_seconds");
  EXPECT_GT(start, 1.7e9);
  EXPECT_LE(start, std::chrono::duration<double>(
                       std::chrono::system_clock::now().time_since_epoch()).count() + 1);
  // The three idle ones and the scrape's own (earlier ones may not be closed yet).
  const std::string open = "\nimucal_http_open_connections ";
  ASSERT_NE(m.find(open), std::string::npos) << m;
  EXPECT_GE(std::stoul(m.substr(m.find(open) + open.size())), 4u) << m;
  EXPECT_NE(m.find("\nimucal_http_requests_waiting 0\n"), std::string::npos) << m;
  EXPECT_NE(m.find("\n# TYPE imucal_log_lines_dropped_total counter\nimucal_log_lines_dropped_total "),
            std::string::npos) << m;
  // Prometheus' own linter (the Debian package prometheus, in the Makefile's
  // TEST_PACKAGES): silent and 0 for a clean exposition.
  if (std::system("command -v promtool >/dev/null") != 0) {
    GTEST_SKIP() << "promtool is not installed (apt-get install prometheus): the exposition "
                    "was not linted";
  }
  const std::string scraped = (dir_ / "metrics.txt").string();
  std::ofstream(scraped) << m;
  EXPECT_EQ(std::system(("promtool check metrics < " + scraped).c_str()), 0) << m;
}

TEST_F(ServiceTest, AccessLogHasOneJsonLinePerRequestWithItsRequestId) {
  StartService();
  httplib::Headers headers = Auth(reader_);
  headers.emplace("X-Request-Id", "lab-42");
  headers.emplace("User-Agent", "lab-robot/2");
  httplib::Client client = Client();
  const auto sent = std::chrono::steady_clock::now();
  httplib::Result given = client.Get("/v1/devices?limit=5", headers);
  const double round_trip_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sent).count();
  ASSERT_EQ(given->status, 200);
  EXPECT_EQ(given->get_header_value("X-Request-Id"), "lab-42");
  httplib::Result made = Get("/v1/devices/NOPE", reader_);
  ASSERT_EQ(made->status, 404);
  const std::string made_id = made->get_header_value("X-Request-Id");
  EXPECT_EQ(made_id.size(), 16u);
  StopService();  // every line is written once its response is

  std::lock_guard<std::mutex> lock(log_mutex_);
  std::string lines;
  for (const std::string& l : access_log_) lines += l + "\n";
  ASSERT_EQ(access_log_.size(), 2u) << lines;
  // The two requests came on two connections, served by two workers: their lines
  // may be written in either order.
  nlohmann::json first = nlohmann::json::parse(access_log_[0]);
  nlohmann::json second = nlohmann::json::parse(access_log_[1]);
  if (first["request_id"] != "lab-42") std::swap(first, second);
  EXPECT_EQ(first["request_id"], "lab-42");
  EXPECT_EQ(first["method"], "GET");
  EXPECT_EQ(first["route"], "/v1/devices");
  EXPECT_EQ(first["status"], 200);
  EXPECT_EQ(first["level"], "info");
  EXPECT_EQ(first["path"], "/v1/devices");
  EXPECT_EQ(first["query"], "limit=5");
  EXPECT_EQ(first["user_agent"], "lab-robot/2");
  EXPECT_EQ(first["key_id"], reader_.substr(4, 12));  // imk_<id>_<secret>
  // The server's time for the request lies within the client's round trip.
  EXPECT_GT(first["duration_ms"].get<double>(), 0);
  EXPECT_LT(first["duration_ms"].get<double>(), round_trip_ms);
  EXPECT_EQ(second["request_id"], made_id);
  EXPECT_EQ(second["path"], "/v1/devices/NOPE");
  EXPECT_EQ(second["route"], "/v1/devices/{serial}");
  EXPECT_EQ(second["status"], 404);
  EXPECT_EQ(second["remote"], "127.0.0.1");
}

}  // namespace
}  // namespace imucal
