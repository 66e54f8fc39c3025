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
