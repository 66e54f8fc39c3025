// The HTTP edge on the wire, against the real service: every framing a request
// could hide in is refused or read and dropped, never run; no head freezes an event
// thread; bodies are refused on their declared size and key before they are read;
// limits, methods and headers answer as RFC 9110 and 9112 say.
#include <chrono>
#include <memory>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/server/raw_connection.h"
#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::Exchange;
using imucal::testing::RawConnection;
using imucal::testing::RunFiles;
using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;
using nlohmann::json;
using namespace std::chrono_literals;

// The value of a response header in `reply` (the first response), or "".
std::string HeaderOf(const std::string& reply, const std::string& name) {
  const std::size_t head_end = reply.find("\r\n\r\n");
  const std::regex field("\r\n" + name + ": ([^\r]*)\r\n", std::regex::icase);
  std::smatch m;
  const std::string head = reply.substr(0, head_end + 2);
  return std::regex_search(head, m, field) ? m[1].str() : "";
}

class HttpEdgeTest : public ServiceTest {
 protected:
  // A stored run, and a request that would reject it if it ever ran.
  void StoreRun() {
    httplib::Result r = Upload("SIM00001", SimulatedRunFiles(1));
    ASSERT_EQ(r->status, 201) << r->body;
    run_path_ = r->get_header_value("Location");
    const std::string body = R"({"reason": "smuggled"})";
    hidden_reject_ = "POST " + run_path_ + "/reject HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                     admin_ + "\r\nContent-Type: application/json\r\nContent-Length: " +
                     std::to_string(body.size()) + "\r\n\r\n" + body;
  }
  // Whether the hidden reject ran.
  bool Rejected() { return Json(Get(run_path_, reader_))["status"] == "rejected"; }

  std::string run_path_, hidden_reject_;
};

TEST_F(HttpEdgeTest, NoRequestHiddenInAnyFramingEverRuns) {
  StartService();
  StoreRun();
  const std::string& hidden = hidden_reject_;
  const std::string n = std::to_string(hidden.size());
  const std::string auth = "Authorization: Bearer " + reader_ + "\r\n";
  struct Case {
    const char* name;
    std::string bytes;
    const char* status;  // of the one response
  } cases[] = {
      {"an unknown method with a body", "FOO / HTTP/1.1\r\nHost: x\r\nContent-Length: " + n +
                                            "\r\n\r\n" + hidden, "HTTP/1.1 501 "},
      {"the body of a GET", "GET /v1/devices HTTP/1.1\r\nHost: x\r\n" + auth +
                                "Content-Length: " + n + "\r\n\r\n" + hidden, "HTTP/1.1 200 "},
      {"two Content-Lengths", "POST /v1/calibrate HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\n"
                              "Content-Length: " + n + "\r\n\r\n" + hidden, "HTTP/1.1 400 "},
      {"a Content-Length list", "POST /v1/calibrate HTTP/1.1\r\nHost: x\r\nContent-Length: 0, " +
                                    n + "\r\n\r\n" + hidden, "HTTP/1.1 400 "},
      {"a percent-encoded Content-Length", "POST /v1/calibrate HTTP/1.1\r\nHost: x\r\n"
                                           "Content-Length: %30\r\n\r\n" + hidden, "HTTP/1.1 400 "},
      {"chunked", "POST /v1/calibrate HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n" +
                      hidden, "HTTP/1.1 411 "},
      {"a head ending in a bare LF", "GET /livez HTTP/1.1\r\nHost: x\n\n" + hidden, "HTTP/1.1 400 "},
      {"obs-fold", "GET /livez HTTP/1.1\r\nHost: x\r\nX-A: 1\r\n Content-Length: " + n +
                       "\r\n\r\n" + hidden, "HTTP/1.1 400 "},
      {"a bare CR", "GET /livez HTTP/1.1\r\nHost: x\rContent-Length: " + n + "\r\n\r\n" + hidden,
       "HTTP/1.1 400 "},
      {"no Host", "POST /v1/calibrate HTTP/1.1\r\nContent-Length: " + n + "\r\n\r\n" + hidden,
       "HTTP/1.1 400 "},
      {"a body refused for its key", "POST /v1/calibrate HTTP/1.1\r\nHost: x\r\nContent-Length: " +
                                         n + "\r\n\r\n" + hidden, "HTTP/1.1 401 "},
      {"HTTP/2", "GET /livez HTTP/2.0\r\nHost: x\r\nContent-Length: " + n + "\r\n\r\n" + hidden,
       "HTTP/1.1 505 "},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string reply = Exchange(port_, c.bytes);
    EXPECT_EQ(reply.rfind(c.status, 0), 0u) << reply.substr(0, 300);
    EXPECT_EQ(RawConnection::Responses(reply), 1) << reply;
    EXPECT_EQ(HeaderOf(reply, "Connection"), "close") << reply.substr(0, 300);
    EXPECT_FALSE(Rejected()) << "the hidden request ran";
  }
}

TEST_F(HttpEdgeTest, HeadsThatNeverEndProperlyFreezeNoEventThread) {
  StartService();
  // One connection per event thread (one per core), each stuck as cpp-httplib's
  // own reading was: a head ending in a bare LF, and LF-terminated lines that keep
  // coming.
  std::vector<std::unique_ptr<RawConnection>> stuck;
  for (unsigned i = 0; i < 2 * std::max(1u, std::thread::hardware_concurrency()); ++i) {
    stuck.push_back(std::make_unique<RawConnection>(port_));
    ASSERT_TRUE(stuck.back()->Send(i % 2 ? "GET /livez HTTP/1.1\r\nHost: x\n\n"
                                         : "GET /livez HTTP/1.1\r\nHost: x\r\nX-A: 1\nX-B: 2\n"));
  }
  // A health check meanwhile is answered at once (a bound, not a benchmark: the
  // old edge held it 10 s).
  RawConnection health(port_);
  ASSERT_TRUE(health.Send("GET /livez HTTP/1.1\r\nHost: x\r\n\r\n"));
  EXPECT_EQ(RawConnection::CompleteResponses(health.ReadResponses(1, 1s)), 1);
  for (auto& c : stuck) {
    const std::string reply = c->ReadToClose(1s);
    EXPECT_EQ(reply.rfind("HTTP/1.1 400 ", 0), 0u) << reply;
    EXPECT_NE(reply.find("bare LF"), std::string::npos) << reply;
    EXPECT_TRUE(c->closed());
  }
}

TEST_F(HttpEdgeTest, APostWithoutContentLengthHasAnEmptyBody) {
  StartService();
  StoreRun();
  RawConnection c(port_);
  ASSERT_TRUE(c.Send("POST " + run_path_ + "/release HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                     admin_ + "\r\n\r\n"));
  // Answered at once (the old edge waited 10 s for a body, then answered 400).
  const std::string reply = c.ReadResponses(1, 1s);
  EXPECT_EQ(reply.rfind("HTTP/1.1 200 ", 0), 0u) << reply;
  EXPECT_EQ(Json(Get(run_path_, reader_))["released"], true);
}

TEST_F(HttpEdgeTest, ADeclaredBodyOverTheLimitIsRefusedBeforeAnyOfItIsSent) {
  config_.max_upload_mb = 1;
  StartService();
  for (const char* expect : {"", "Expect: 100-continue\r\n"}) {
    SCOPED_TRACE(expect);
    RawConnection c(port_);
    ASSERT_TRUE(c.Send("POST /v1/devices/SIM00001/runs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                       writer_ + "\r\nContent-Type: multipart/form-data; boundary=b\r\n" + expect +
                       "Content-Length: 104857600\r\n\r\n"));
    const std::string reply = c.ReadToClose(1s);
    EXPECT_EQ(reply.rfind("HTTP/1.1 413 ", 0), 0u) << reply;
    EXPECT_NE(reply.find("larger than the limit of 1 MB"), std::string::npos) << reply;
    EXPECT_EQ(reply.find("100 Continue"), std::string::npos) << reply;
    EXPECT_TRUE(c.closed());
  }
}

TEST_F(HttpEdgeTest, ContinueIsSentOnlyToAClientWithTheKey) {
  StartService();
  const std::string body = R"({"positions": []})";
  const auto head = [&](const std::string& key) {
    return "POST /v1/calibrate HTTP/1.1\r\nHost: x\r\n" +
           (key.empty() ? std::string() : "Authorization: Bearer " + key + "\r\n") +
           "Content-Type: application/json\r\nExpect: 100-continue\r\nContent-Length: " +
           std::to_string(body.size()) + "\r\n\r\n";
  };
  for (const auto& [key, status] : {std::pair{std::string(), "HTTP/1.1 401 "},
                                    std::pair{reader_, "HTTP/1.1 403 "}}) {
    RawConnection c(port_);
    ASSERT_TRUE(c.Send(head(key)));
    const std::string reply = c.ReadToClose(1s);
    EXPECT_EQ(reply.rfind(status, 0), 0u) << reply;
    EXPECT_EQ(HeaderOf(reply, "Connection"), "close");
  }
  RawConnection c(port_);
  ASSERT_TRUE(c.Send(head(writer_)));
  const std::string interim = c.Read(1s, [](const std::string& s) { return s.find("\r\n\r\n") != std::string::npos; });
  ASSERT_EQ(interim.rfind("HTTP/1.1 100 Continue\r\n\r\n", 0), 0u) << interim;
  ASSERT_TRUE(c.Send(body));
  const std::string reply = c.ReadResponses(2, 2s);
  EXPECT_NE(reply.find("HTTP/1.1 400 "), std::string::npos) << reply;  // no poses: a 400 of the API
}

TEST_F(HttpEdgeTest, OnlyGetRoutesAreOpenedToAnonymousClients) {
  config_.anonymous_read = true;
  StartService();
  EXPECT_EQ(Get("/v1/devices", "")->status, 200);
  const std::string summaries = R"({"positions": [{"accel_mean": [0, 0, 9.81], "gyro_mean": [0, 0, 0]}]})";
  EXPECT_EQ(PostJson("/v1/calibrate", summaries, "")->status, 401);
  // A read key may not calibrate either: the route computes what an upload does.
  httplib::Result r = PostJson("/v1/calibrate", summaries, reader_);
  EXPECT_EQ(r->status, 403);
  EXPECT_NE(Json(r)["detail"].get<std::string>().find("needs write"), std::string::npos);
}

TEST_F(HttpEdgeTest, EveryNumberOfAnUploadHasBoundsInBothForms) {
  StartService();
  const json pose = {{"accel_mean", {0.01, -0.02, 9.81}}, {"gyro_mean", {1e-3, 2e-3, -1e-3}},
                     {"accel_std", {0.01, 0.01, 0.01}}, {"gyro_std", {1e-3, 1e-3, 1e-3}},
                     {"samples", 2000}};
  const auto with = [&](const char* field, json value) {
    json p = pose;
    p[field] = std::move(value);
    return json{{"positions", {p}}}.dump();
  };
  struct Case {
    const char* name;
    std::string body;
    std::string detail;
  } json_cases[] = {
      {"a huge gyro mean", with("gyro_mean", {1e300, 0, 0}), "the gyroscope reads 1e+300 rad/s"},
      {"a negative accel std", with("accel_std", {-0.01, 0.01, 0.01}),
       "Acc_X: a standard deviation of -0.01 is not one of a still IMU"},
      {"an accel std of a shaken IMU", with("accel_std", {50, 0.01, 0.01}), "is not one of a still IMU"},
      {"one sample", with("samples", 1), "samples must be a whole number from 2"},
      {"a threshold below zero", json{{"outlier_threshold", -1}, {"positions", {pose}}}.dump(),
       "field outlier_threshold: -1 is outside 0 to 100"},
      {"a height in orbit", json{{"height_m", 4e5}, {"positions", {pose}}}.dump(),
       "field height_m: 400000 is outside -1000 to 10000"},
  };
  for (const Case& c : json_cases) {
    SCOPED_TRACE(c.name);
    httplib::Result r = PostJson("/v1/devices/SIM00001/runs", c.body, writer_);
    EXPECT_EQ(r->status, 422) << r->body;
    EXPECT_NE(Json(r)["detail"].get<std::string>().find(c.detail), std::string::npos) << r->body;
  }
  for (const auto& [field, value, detail] :
       {std::tuple{"outlier_threshold", "-1", "field outlier_threshold: -1 is outside 0 to 100"},
        std::tuple{"gravity_m_s2", "98.1", "field gravity_m_s2: 98.1 is outside 9.7 to 9.9"},
        std::tuple{"latitude_deg", "1e300", "field latitude_deg: 1e+300 is outside -90 to 90"}}) {
    SCOPED_TRACE(field);
    httplib::Result r = Upload("SIM00001", SimulatedRunFiles(1), {{field, value}});
    EXPECT_EQ(r->status, 422) << r->body;
    EXPECT_NE(Json(r)["detail"].get<std::string>().find(detail), std::string::npos) << r->body;
  }
  EXPECT_EQ(StoredRuns(), 0);
}

TEST_F(HttpEdgeTest, UnknownMethodsAndUnreadableHeadsMakeNoNewMetricSeries) {
  StartService();
  for (const char* method : {"FOO1", "FOO2", "PROPFIND", "BAR"}) {
    Exchange(port_, std::string(method) + " / HTTP/1.1\r\nHost: x\r\nX-A: 1\r\nX-B: 2\r\n\r\n");
  }
  // Refused after five header lines: counted once, not once per line.
  Exchange(port_, "GET / HTTP/1.1\r\nHost: x\r\nA: 1\r\nB: 2\r\nC: 3\r\nD: 4\n\n");
  const std::string metrics = Client().Get("/metrics")->body;
  for (const char* absent : {"FOO1", "FOO2", "PROPFIND", "BAR", "X-A"}) {
    EXPECT_EQ(metrics.find(absent), std::string::npos) << absent << " in\n" << metrics;
  }
  EXPECT_NE(metrics.find("imucal_http_requests_total{route=\"unparsed\",method=\"OTHER\","
                         "status=\"501\"} 4\n"), std::string::npos) << metrics;
  // Its request line was valid: the route it names is counted, and logged.
  EXPECT_NE(metrics.find("imucal_http_requests_total{route=\"/\",method=\"GET\","
                         "status=\"400\"} 1\n"), std::string::npos) << metrics;
  // Latency buckets from 50 microseconds.
  EXPECT_NE(metrics.find("le=\"5e-05\""), std::string::npos);
  std::lock_guard<std::mutex> lock(log_mutex_);
  ASSERT_EQ(access_log_.size(), 6u);  // one line per refused request, and the scrape's
  const nlohmann::json bare_lf = nlohmann::json::parse(access_log_[4]);
  EXPECT_EQ(bare_lf["method"], "GET");
  EXPECT_EQ(bare_lf["path"], "/");
  EXPECT_EQ(bare_lf["route"], "/");
  EXPECT_EQ(bare_lf["status"], 400);
}

TEST_F(HttpEdgeTest, SerialsOfDotsAreRefused) {
  StartService();
  for (const char* serial : {".", "..", "...", "%2E%2E"}) {
    SCOPED_TRACE(serial);
    const std::string reply = Exchange(
        port_, "GET /v1/devices/" + std::string(serial) + "/calibration HTTP/1.1\r\nHost: x\r\n"
               "Authorization: Bearer " + reader_ + "\r\nConnection: close\r\n\r\n");
    EXPECT_EQ(reply.rfind("HTTP/1.1 400 ", 0), 0u) << reply;
    EXPECT_NE(reply.find("is not valid"), std::string::npos) << reply;
  }
  EXPECT_EQ(Upload("...", SimulatedRunFiles(1))->status, 400);
  EXPECT_EQ(StoredRuns(), 0);
}

TEST_F(HttpEdgeTest, EveryResponseSaysNosniffAndBearerIsCaseInsensitive) {
  StartService();
  for (const char* scheme : {"Bearer", "bearer", "BEARER"}) {
    httplib::Result r = Client().Get("/v1/devices", {{"Authorization", std::string(scheme) + " " + reader_}});
    EXPECT_EQ(r->status, 200) << scheme;
    EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff");
  }
  httplib::Result problem = Get("/v1/devices/NOPE", reader_);
  EXPECT_EQ(problem->status, 404);
  EXPECT_EQ(problem->get_header_value("X-Content-Type-Options"), "nosniff");
  const std::string refused = Exchange(port_, "GET / HTTP/1.1\n\n");
  EXPECT_EQ(HeaderOf(refused, "X-Content-Type-Options"), "nosniff") << refused;
}

TEST_F(HttpEdgeTest, AWrongMethodOnAKnownPathIs405WithAllow) {
  StartService();
  for (const auto& [request, allow] :
       {std::pair{"DELETE /v1/devices HTTP/1.1", "GET, HEAD, OPTIONS"},
        std::pair{"PUT /v1/devices/SIM00001/runs HTTP/1.1", "GET, HEAD, OPTIONS, POST"},
        std::pair{"GET /v1/calibrate HTTP/1.1", "OPTIONS, POST"}}) {
    SCOPED_TRACE(request);
    const std::string reply =
        Exchange(port_, std::string(request) + "\r\nHost: x\r\nConnection: close\r\n\r\n");
    EXPECT_EQ(reply.rfind("HTTP/1.1 405 ", 0), 0u) << reply;
    EXPECT_EQ(HeaderOf(reply, "Allow"), allow) << reply;
  }
  EXPECT_EQ(Exchange(port_, "GET /nowhere HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
                .rfind("HTTP/1.1 404 ", 0), 0u);
}

TEST_F(HttpEdgeTest, ANotModifiedHasNoContentLengthFromMemoryOrFromAWorker) {
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1))->status, 201);
  const std::string lookup = "GET /v1/devices/SIM00001/calibration HTTP/1.1\r\nHost: x\r\n"
                             "Authorization: Bearer " + reader_ + "\r\n";
  const std::string first = Exchange(port_, lookup + "Connection: close\r\n\r\n");
  const std::string etag = HeaderOf(first, "ETag");
  ASSERT_FALSE(etag.empty()) << first;
  const std::string conditional = lookup + "If-None-Match: " + etag + "\r\nConnection: close\r\n\r\n";
  // From memory: the lookup is cached.
  const std::string cached = Exchange(port_, conditional);
  EXPECT_EQ(cached.rfind("HTTP/1.1 304 ", 0), 0u) << cached;
  EXPECT_EQ(HeaderOf(cached, "Content-Length"), "") << cached;
  EXPECT_EQ(HeaderOf(cached, "ETag"), etag);
  // From a worker: another device's upload empties the cache, not this lookup.
  ASSERT_EQ(Upload("SIM00002", SimulatedRunFiles(2, "SIM00002"))->status, 201);
  const std::string rebuilt = Exchange(port_, conditional);
  EXPECT_EQ(rebuilt.rfind("HTTP/1.1 304 ", 0), 0u) << rebuilt;
  EXPECT_EQ(HeaderOf(rebuilt, "Content-Length"), "") << rebuilt;
}

// The API serves whole representations: a Range (and If-Range), well-formed or
// not, changes no answer, from a worker (the first lookup after an upload, a
// device's runs) or from memory (the lookup once cached).
// What a shared cache must key on: Accept-Encoding for every answer the server
// may gzip (and the 304s that stand for them), from memory or not; Accept where
// the representation is negotiated (the certificate, PDF or HTML). Problem
// documents are never compressed, and say nothing.
TEST_F(HttpEdgeTest, AnswersSayWhatTheyVaryOn) {
  StartService();
  httplib::Result uploaded = Upload("SIM00001", SimulatedRunFiles(1));
  ASSERT_EQ(uploaded->status, 201) << uploaded->body;
  const std::string run = "/v1/devices/SIM00001/runs/" + Json(uploaded)["run_id"].get<std::string>();
  ASSERT_EQ(PostJson(run + "/release", "", admin_)->status, 200);
  const auto get = [&](const std::string& path, httplib::Headers headers) {
    headers.emplace("Authorization", "Bearer " + reader_);
    headers.emplace("Accept-Encoding", "gzip");
    httplib::Result r = Client().Get(path.c_str(), headers);
    EXPECT_TRUE(r) << path;
    return r;
  };
  const std::string lookup = "/v1/devices/SIM00001/calibration";
  for (int i = 0; i < 2; ++i) {  // composed by a worker, then answered from memory
    httplib::Result r = get(lookup, {});
    EXPECT_EQ(r->status, 200);
    EXPECT_EQ(r->get_header_value("Vary"), "Accept-Encoding") << "request " << i;
    if (i == 1) {
      httplib::Result same = get(lookup, {{"If-None-Match", r->get_header_value("ETag")}});
      EXPECT_EQ(same->status, 304);
      EXPECT_EQ(same->get_header_value("Vary"), "Accept-Encoding");
    }
  }
  EXPECT_EQ(get("/v1/fleet", {})->get_header_value("Vary"), "Accept-Encoding");
  EXPECT_EQ(get(run + "/certificate", {})->get_header_value("Vary"), "Accept");
  httplib::Result html = get(run + "/certificate", {{"Accept", "text/html"}});
  EXPECT_EQ(html->status, 200);
  EXPECT_EQ(html->get_header_value("Vary"), "Accept, Accept-Encoding");
  httplib::Result missing = get("/v1/devices/NOPE/calibration", {});
  EXPECT_EQ(missing->status, 404);
  EXPECT_FALSE(missing->has_header("Vary"));
}

TEST_F(HttpEdgeTest, RangeHeadersAreIgnoredOnEveryRoute) {
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(1))->status, 201);
  for (const char* range : {"bytes=oops", "bytes=0-9", "lines=1-"}) {
    for (const char* path : {"/v1/devices/SIM00001/calibration", "/v1/devices/SIM00001/runs"}) {
      const std::string request = std::string("GET ") + path +
                                  " HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + reader_ +
                                  "\r\nRange: " + range +
                                  "\r\nIf-Range: \"x\"\r\nConnection: close\r\n\r\n";
      const std::string reply = Exchange(port_, request);
      EXPECT_EQ(reply.rfind("HTTP/1.1 200 ", 0), 0u) << path << ", Range: " << range << "\n"
                                                     << reply.substr(0, 300);
      EXPECT_EQ(HeaderOf(reply, "Content-Range"), "") << reply.substr(0, 300);
    }
  }
}

// A stop while an upload's body is arriving: the client is told to send it again
// (503 with Retry-After, the connection closed), not that its request was
// malformed, so that imucal upload retries it.
TEST_F(HttpEdgeTest, AStopWhileABodyArrivesAnswers503SoTheClientSendsItAgain) {
  StartService();
  RawConnection c(port_);
  ASSERT_TRUE(c.connected());
  c.Send("POST /v1/devices/SIM00001/runs HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + writer_ +
         "\r\nContent-Type: multipart/form-data; boundary=b\r\nContent-Length: 100000\r\n\r\n"
         "--b\r\n");
  // Time for the head to reach a worker, which then waits for the body; a stop
  // before that is answered the same (the queued request is served, its body cut).
  std::this_thread::sleep_for(200ms);
  std::thread stopper([this] { StopService(); });
  const std::string reply = c.ReadToClose(10s);
  stopper.join();
  EXPECT_EQ(reply.rfind("HTTP/1.1 503 ", 0), 0u) << reply;
  EXPECT_EQ(HeaderOf(reply, "Retry-After"), "1") << reply;
  EXPECT_EQ(HeaderOf(reply, "Connection"), "close") << reply;
  EXPECT_NE(reply.find("the server is stopping"), std::string::npos) << reply;
  // The cause has its event line, before the access line of the same request.
  std::lock_guard<std::mutex> lock(log_mutex_);
  std::vector<json> events;
  for (const std::string& line : access_log_) {
    const json j = json::parse(line);
    if (j.contains("cause")) events.push_back(j);
  }
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0]["level"], "error");
  EXPECT_EQ(events[0]["status"], 503);
  EXPECT_NE(events[0]["cause"].get<std::string>().find("the server is stopping"), std::string::npos);
  EXPECT_EQ(events[0]["request_id"], json::parse(reply.substr(reply.find("\r\n\r\n") + 4))["request_id"]);
}

TEST_F(HttpEdgeTest, ABodyThatStallsIsAnswered408) {
  config_.body_timeout = 1s;
  StartService();
  RawConnection c(port_);
  ASSERT_TRUE(c.Send("POST /v1/calibrate HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + writer_ +
                     "\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{\"pos"));
  const std::string reply = c.ReadToClose(5s);
  EXPECT_EQ(reply.rfind("HTTP/1.1 408 ", 0), 0u) << reply;
  EXPECT_NE(reply.find("did not arrive in time"), std::string::npos) << reply;
  EXPECT_TRUE(c.closed());
}

TEST_F(HttpEdgeTest, TheAccessLogCountsUploadBytesInMilliseconds) {
  StartService();
  const RunFiles run = SimulatedRunFiles(1);
  ASSERT_EQ(Upload("SIM00001", run)->status, 201);
  std::size_t files = 0;
  for (const auto& [name, content] : run.files) files += content.size();
  std::lock_guard<std::mutex> lock(log_mutex_);
  ASSERT_FALSE(access_log_.empty());
  const json line = json::parse(access_log_.back());
  EXPECT_EQ(line["route"], "/v1/devices/{serial}/runs");
  EXPECT_GT(line["bytes_in"].get<std::size_t>(), files);  // the files and their multipart framing
  EXPECT_TRUE(std::regex_match(line["time"].get<std::string>(),
                               std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z)")))
      << line["time"];
}

// The status line's phrase and the problem's title, whichever path answered: the
// library (a 422 from a worker), the event server (a 413 on the declared length,
// a 404 from memory) or the head reader (a 400).
TEST_F(HttpEdgeTest, AProblemsTitleIsItsStatusLinesPhraseAndItsTypeIsAPage) {
  StartService();
  const std::string auth = "Authorization: Bearer " + writer_ + "\r\n";
  const std::string form = "--b\r\nContent-Disposition: form-data; name=\"latitude_deg\"\r\n\r\n95\r\n"
                           "--b\r\nContent-Disposition: form-data; name=\"r\"; filename=\"a.txt\"\r\n\r\n"
                           "x\r\n--b--\r\n";
  for (const auto& [request, status] : {
           std::pair{"POST /v1/devices/SIM00001/runs HTTP/1.1\r\nHost: x\r\n" + auth +
                         "Content-Type: multipart/form-data; boundary=b\r\nContent-Length: " +
                         std::to_string(form.size()) + "\r\nConnection: close\r\n\r\n" + form,
                     422},
           std::pair{"POST /v1/devices/SIM00001/runs HTTP/1.1\r\nHost: x\r\n" + auth +
                         "Content-Length: 999999999\r\n\r\n",
                     413},
           std::pair{"GET /v1/devices/NOPE/calibration HTTP/1.1\r\nHost: x\r\n" + auth +
                         "Connection: close\r\n\r\n",
                     404},
           std::pair{std::string("GET / HTTP/1.1\r\nHost: x\n\n"), 400}}) {
    SCOPED_TRACE(status);
    const std::string reply = Exchange(port_, request);
    const std::size_t space = reply.find(' ', 9);
    ASSERT_EQ(reply.substr(9, 3), std::to_string(status)) << reply;
    const std::string phrase = reply.substr(space + 1, reply.find("\r\n") - space - 1);
    const json problem = json::parse(reply.substr(reply.find("\r\n\r\n") + 4));
    EXPECT_EQ(problem["title"], phrase);
    EXPECT_EQ(problem["request_id"], HeaderOf(reply, "X-Request-Id"));
    httplib::Result page = Client().Get(problem["type"].get<std::string>());
    ASSERT_EQ(page->status, 200) << problem["type"];
    EXPECT_EQ(page->body.rfind(problem["type"].get<std::string>() + ": " + std::to_string(status) +
                                   " " + phrase + "\n\n", 0),
              0u)
        << page->body;
    if (status == 422) {
      EXPECT_EQ(problem["instance"], "/v1/devices/SIM00001/runs");
      EXPECT_EQ(problem["errors"], json::parse(R"([{"detail": "field latitude_deg: 95 is outside )"
                                               R"(-90 to 90", "pointer": "#/latitude_deg"}])"));
    } else {
      EXPECT_FALSE(problem.contains("errors")) << problem;
    }
  }
  EXPECT_EQ(Client().Get("/problems/nope")->status, 404);
}

TEST_F(HttpEdgeTest, ATraceparentIsLoggedAndAnsweredWithTheServersSpan) {
  StartService();
  const std::string trace = "4bf92f3577b34da6a3ce929d0e0e4736";
  httplib::Headers headers = Auth(reader_);
  headers.emplace("traceparent", "00-" + trace + "-00f067aa0ba902b7-01");
  httplib::Result traced = Client().Get("/v1/devices", headers);
  ASSERT_EQ(traced->status, 200);
  const std::string answered = traced->get_header_value("traceresponse");
  ASSERT_TRUE(std::regex_match(answered, std::regex("00-" + trace + "-[0-9a-f]{16}-01"))) << answered;
  httplib::Result plain = Get("/v1/devices", reader_);
  EXPECT_FALSE(plain->has_header("traceresponse"));
  StopService();
  std::lock_guard<std::mutex> lock(log_mutex_);
  ASSERT_EQ(access_log_.size(), 2u);
  json line = json::parse(access_log_[0]), other = json::parse(access_log_[1]);
  if (line["trace_id"] != trace) std::swap(line, other);
  EXPECT_EQ(line["trace_id"], trace);
  EXPECT_EQ(line["parent_id"], "00f067aa0ba902b7");
  EXPECT_EQ(line["span_id"], answered.substr(36, 16));
  EXPECT_EQ(other["trace_id"], "");
}

TEST_F(HttpEdgeTest, CorsIsOffByDefault) {
  StartService();
  StoreRun();
  for (const std::string& request :
       {std::string("OPTIONS /v1/devices HTTP/1.1\r\nHost: x\r\nOrigin: https://lab.example\r\n"
                    "Access-Control-Request-Method: GET\r\nConnection: close\r\n\r\n"),
        "GET /v1/devices HTTP/1.1\r\nHost: x\r\nOrigin: https://lab.example\r\nAuthorization: "
        "Bearer " + reader_ + "\r\nConnection: close\r\n\r\n"}) {
    const std::string reply = Exchange(port_, request);
    EXPECT_EQ(reply.find("Access-Control-"), std::string::npos) << reply;
    EXPECT_EQ(HeaderOf(reply, "Vary").find("Origin"), std::string::npos) << reply;
  }
  const std::string options = Exchange(port_, "OPTIONS /v1/devices HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(options.rfind("HTTP/1.1 204 ", 0), 0u) << options;
  EXPECT_EQ(HeaderOf(options, "Allow"), "GET, HEAD, OPTIONS");
  // A 204 has neither a body nor a Content-Length (RFC 9110 §8.6).
  EXPECT_EQ(HeaderOf(options, "Content-Length"), "") << options;
  EXPECT_EQ(options.substr(options.find("\r\n\r\n") + 4), "") << options;
  EXPECT_EQ(Exchange(port_, "OPTIONS /nowhere HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
                .rfind("HTTP/1.1 404 ", 0), 0u);
}

TEST_F(HttpEdgeTest, AnAllowedOriginIsAnsweredForCorsAndAnotherIsNot) {
  config_.cors_origins = {"https://lab.example", "http://127.0.0.1:5173"};
  StartService();
  StoreRun();
  const auto preflight = [&](const std::string& origin, const std::string& path) {
    return Exchange(port_, "OPTIONS " + path + " HTTP/1.1\r\nHost: x\r\nOrigin: " + origin +
                               "\r\nAccess-Control-Request-Method: POST\r\n"
                               "Access-Control-Request-Headers: authorization, content-type\r\n"
                               "Connection: close\r\n\r\n");
  };
  const std::string allowed = preflight("https://lab.example", "/v1/devices/SIM00001/runs");
  EXPECT_EQ(allowed.rfind("HTTP/1.1 204 ", 0), 0u) << allowed;
  EXPECT_EQ(HeaderOf(allowed, "Access-Control-Allow-Origin"), "https://lab.example");
  EXPECT_EQ(HeaderOf(allowed, "Access-Control-Allow-Methods"), "GET, HEAD, OPTIONS, POST");
  EXPECT_NE(HeaderOf(allowed, "Access-Control-Allow-Headers").find("Authorization"), std::string::npos);
  EXPECT_EQ(HeaderOf(allowed, "Access-Control-Max-Age"), "600");
  EXPECT_NE(HeaderOf(allowed, "Vary").find("Origin"), std::string::npos) << allowed;
  EXPECT_EQ(allowed.find("Access-Control-Allow-Credentials"), std::string::npos);
  for (const std::string other : {"https://evil.example", "https://lab.example:8443", "null"}) {
    const std::string refused = preflight(other, "/v1/devices/SIM00001/runs");
    EXPECT_EQ(refused.rfind("HTTP/1.1 204 ", 0), 0u) << refused;
    EXPECT_EQ(refused.find("Access-Control-"), std::string::npos) << refused;
  }
  // Answers, from a worker and from memory (the lookup, asked twice), to each origin.
  for (const std::string& path : {std::string("/v1/devices"), std::string("/v1/devices/SIM00001/calibration"),
                                  std::string("/v1/devices/SIM00001/calibration")}) {
    for (const auto& [origin, allow] : {std::pair{"http://127.0.0.1:5173", true},
                                        std::pair{"https://evil.example", false}}) {
      SCOPED_TRACE(path + " from " + origin);
      const std::string reply = Exchange(
          port_, "GET " + path + " HTTP/1.1\r\nHost: x\r\nOrigin: " + origin +
                     "\r\nAuthorization: Bearer " + reader_ + "\r\nConnection: close\r\n\r\n");
      EXPECT_EQ(reply.rfind("HTTP/1.1 200 ", 0), 0u) << reply;
      EXPECT_EQ(HeaderOf(reply, "Access-Control-Allow-Origin"), allow ? origin : "");
      EXPECT_EQ(HeaderOf(reply, "Access-Control-Expose-Headers").find("ETag") != std::string::npos, allow);
      EXPECT_NE(HeaderOf(reply, "Vary").find("Origin"), std::string::npos) << reply;
    }
  }
}

TEST_F(HttpEdgeTest, CorsForAnyOriginAnswersEveryRequestAlike) {
  config_.cors_origins = {"*"};
  StartService();
  for (const std::string origin : {"Origin: https://anywhere.example\r\n", ""}) {
    SCOPED_TRACE(origin);
    const std::string reply = Exchange(port_, "GET /v1/devices HTTP/1.1\r\nHost: x\r\n" + origin +
                                                  "Authorization: Bearer " + reader_ +
                                                  "\r\nConnection: close\r\n\r\n");
    EXPECT_EQ(HeaderOf(reply, "Access-Control-Allow-Origin"), "*") << reply;
    EXPECT_NE(HeaderOf(reply, "Access-Control-Expose-Headers"), "") << reply;
    EXPECT_EQ(HeaderOf(reply, "Vary").find("Origin"), std::string::npos) << reply;
  }
}

// A field name a client sent is pointed at with its '~' and '/' escaped (RFC 6901),
// and percent-encoded where a URI fragment needs it; never parsed as a pointer.
TEST_F(HttpEdgeTest, PointersToFieldsAClientNamedAreEscaped) {
  StartService();
  httplib::Result upload = PostJson("/v1/devices/SIM00001/runs",
                                    R"({"positions": [{"accel_mean": [0, 0, 9.8], "gyro_mean": [0, 0, 0], "a~b/c d": 1}]})",
                                    writer_);
  ASSERT_EQ(upload->status, 400) << upload->body;
  EXPECT_EQ(Json(upload)["errors"][0]["pointer"], "#/positions/0/a~0b~1c%20d") << upload->body;
  httplib::Result profile =
      PostJson("/v1/models/MTi-630/profile", R"({"tolerances": {"x~": 1}})", admin_);
  ASSERT_EQ(profile->status, 400) << profile->body;
  EXPECT_EQ(Json(profile)["errors"][0]["pointer"], "#/tolerances/x~0") << profile->body;
}

}  // namespace
}  // namespace imucal
