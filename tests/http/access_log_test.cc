// Access-log lines and request ids.
#include "http/access_log.h"

#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace imucal {
namespace {

TEST(AccessLogTest, ALineIsOneJsonObjectWithMilliseconds) {
  const std::string line = AccessLogLine({"id-1", "127.0.0.1", "GET", "/v1/devices\"\n\xff", "/v1/devices",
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
  const auto line = [&](int status, std::string_view target, std::string_view authorization) {
    return nlohmann::json::parse(AccessLogLine(
        {"id", "127.0.0.1", "GET", target, "/v1/devices/{serial}/calibration", status, 0.001, 0, 10,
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
  EXPECT_EQ(RequestId("abc.DEF_1:2-3"), "abc.DEF_1:2-3");
  const std::string too_long(65, 'a');
  for (const std::string& given : {std::string(), std::string("has space"), std::string("quote\""), too_long}) {
    const std::string id = RequestId(std::string_view(given));
    EXPECT_TRUE(std::regex_match(id, std::regex("[0-9a-f]{16}"))) << given << " -> " << id;
  }
  EXPECT_NE(RequestId(std::nullopt), RequestId(std::nullopt));
}

}  // namespace
}  // namespace imucal
