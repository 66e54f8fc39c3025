// Access-log lines and request ids.
#include "http/access_log.h"

#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace imucal {
namespace {

TEST(AccessLogTest, ALineIsOneJsonObjectWithMilliseconds) {
  const RequestIds ids = RequestIds::Of("id-1", std::nullopt);
  const std::string line = AccessLogLine({ids, "127.0.0.1", "GET", "/v1/devices\"\n\xff", "/v1/devices",
                                          200, 0.00025, 0, 1234},
                                         1710411721.25);
  const nlohmann::json j = nlohmann::json::parse(line);  // throws if it is not JSON
  EXPECT_EQ(j["time"], "2024-03-14T10:22:01.250Z");
  EXPECT_EQ(j["request_id"], "id-1");
  EXPECT_EQ(j["path"].get<std::string>().substr(0, 13), "/v1/devices\"\n");  // escaped, kept
  EXPECT_EQ(j["status"], 200);
  EXPECT_EQ(j["duration_ms"], 0.25);
  EXPECT_EQ(j["bytes_out"], 1234);
  EXPECT_EQ(line.find('\n'), std::string::npos);
}

TEST(AccessLogTest, ALineHasTheLevelTheQueryWithoutSecretsTheKeyIdAndTheUserAgent) {
  const std::string token = "imk_0123456789ab_" + std::string(64, 'f');
  const RequestIds ids = RequestIds::Of("id", std::nullopt);
  const auto line = [&](int status, std::string_view target, std::string_view authorization) {
    return nlohmann::json::parse(AccessLogLine(
        {ids, "127.0.0.1", "GET", target, "/v1/devices/{serial}/calibration", status, 0.001, 0, 10,
         "curl/7.88.1\n", authorization},
        1710411721.25));
  };
  const nlohmann::json ok = line(200, "/v1/devices/A/calibration?format=px4&token=abc&key", "Bearer " + token);
  EXPECT_EQ(ok["level"], "info");
  EXPECT_EQ(ok["path"], "/v1/devices/A/calibration");
  EXPECT_EQ(ok["query"], "format=px4&token=***&key");
  EXPECT_EQ(ok["key_id"], "0123456789ab");
  EXPECT_EQ(ok["user_agent"], "curl/7.88.1\n");
  const nlohmann::json refused = line(401, "/v1/devices/A/calibration", "Bearer not-a-key");
  EXPECT_EQ(refused["level"], "warn");
  EXPECT_EQ(refused["query"], "");
  EXPECT_EQ(refused["key_id"], "");
  EXPECT_EQ(line(503, "/", "")["level"], "error");
}

TEST(AccessLogTest, RequestIdsAreTheClientsPlainTokensOrNewOnes) {
  EXPECT_EQ(RequestIds::Of("abc.DEF_1:2-3", std::nullopt).request_id, "abc.DEF_1:2-3");
  const std::string too_long(65, 'a');
  for (const std::string& given : {std::string(), std::string("has space"), std::string("quote\""), too_long}) {
    const std::string id = RequestIds::Of(std::string_view(given), std::nullopt).request_id;
    EXPECT_TRUE(std::regex_match(id, std::regex("[0-9a-f]{16}"))) << given << " -> " << id;
  }
  EXPECT_NE(RequestIds::Of(std::nullopt, std::nullopt).request_id,
            RequestIds::Of(std::nullopt, std::nullopt).request_id);
}

// W3C Trace Context's own example (§3.2.2.1 and the test suite's cases).
TEST(AccessLogTest, AValidTraceparentNamesTheTraceAndTheServersSpan) {
  const std::string example = "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01";
  const RequestIds ids = RequestIds::Of("r1", example);
  EXPECT_EQ(ids.trace_id, "4bf92f3577b34da6a3ce929d0e0e4736");
  EXPECT_EQ(ids.parent_id, "00f067aa0ba902b7");
  EXPECT_TRUE(std::regex_match(ids.span_id, std::regex("[0-9a-f]{16}"))) << ids.span_id;
  EXPECT_EQ(ids.TraceResponse(), "00-4bf92f3577b34da6a3ce929d0e0e4736-" + ids.span_id + "-01");
  const nlohmann::json line = nlohmann::json::parse(
      AccessLogLine({ids, "127.0.0.1", "GET", "/livez", "/livez", 200, 0.001, 0, 2}, 1.7e9));
  EXPECT_EQ(line["trace_id"], ids.trace_id);
  EXPECT_EQ(line["parent_id"], "00f067aa0ba902b7");
  EXPECT_EQ(line["span_id"], ids.span_id);
  // A later version may carry more after the flags; version 00 may not.
  EXPECT_EQ(RequestIds::Of("r", "cc-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01-what")
                .trace_id,
            "4bf92f3577b34da6a3ce929d0e0e4736");
  for (const std::string bad : {
           "00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01-x",  // 00 with more
           "ff-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01",    // version ff
           "00-00000000000000000000000000000000-00f067aa0ba902b7-01",    // a zero trace id
           "00-4bf92f3577b34da6a3ce929d0e0e4736-0000000000000000-01",    // a zero parent id
           "00-4BF92F3577B34DA6A3CE929D0E0E4736-00f067aa0ba902b7-01",    // upper case
           "00-4bf92f3577b34da6a3ce929d0e0e473-00f067aa0ba902b7-01",     // one digit short
           "00_4bf92f3577b34da6a3ce929d0e0e4736_00f067aa0ba902b7_01", ""}) {
    SCOPED_TRACE(bad);
    const RequestIds refused = RequestIds::Of("r", bad);
    EXPECT_EQ(refused.trace_id, "");
    EXPECT_EQ(refused.span_id, "");
    EXPECT_EQ(refused.TraceResponse(), "");
  }
}

TEST(AccessLogTest, AServerErrorHasAnEventLineWithItsCause) {
  const RequestIds ids = RequestIds::Of("r-503", std::nullopt);
  const nlohmann::json line = nlohmann::json::parse(
      ServerErrorLine(ids, 503, "the database is busy \"locked\"\n", 1710411721.25));
  EXPECT_EQ(line["level"], "error");
  EXPECT_EQ(line["message"], "unavailable");
  EXPECT_EQ(line["request_id"], "r-503");
  EXPECT_EQ(line["status"], 503);
  EXPECT_EQ(line["cause"], "the database is busy \"locked\"\n");
  EXPECT_EQ(line["time"], "2024-03-14T10:22:01.250Z");
}

}  // namespace
}  // namespace imucal
