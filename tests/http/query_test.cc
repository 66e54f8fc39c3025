// Query strings, case by case.
#include "http/query.h"

#include <gtest/gtest.h>

namespace imucal {
namespace {

TEST(QueryTest, ReadsFormEncodedParameters) {
  const struct {
    const char* raw;
    QueryParams expected;
  } cases[] = {
      {"", {}},
      {"format=csv", {{"format", "csv"}}},
      {"limit=5&cursor=7%3A1.5e9", {{"limit", "5"}, {"cursor", "7:1.5e9"}}},
      {"file=a+b%2Bc.txt", {{"file", "a b+c.txt"}}},
      {"format", {{"format", ""}}},
      {"&&format=json&", {{"format", "json"}}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.raw);
    Result<QueryParams> q = ParseQuery(c.raw, {"format", "limit", "cursor", "file"});
    ASSERT_TRUE(q.ok()) << q.status().message();
    EXPECT_EQ(*q, c.expected);
  }
}

TEST(QueryTest, RefusesUnknownAndRepeatedParameters) {
  const struct {
    const char* raw;
    const char* detail;
  } cases[] = {
      {"formt=csv", "query parameter 'formt' is not one this route takes (it takes format, limit)"},
      {"format=csv&format=json", "query parameter format is given twice"},
      {"f%6Frmat=a&format=b", "given twice"},  // the same name, decoded
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.raw);
    Result<QueryParams> q = ParseQuery(c.raw, {"format", "limit"});
    ASSERT_FALSE(q.ok());
    EXPECT_EQ(q.status().code(), StatusCode::kMalformed);
    EXPECT_NE(q.status().message().find(c.detail), std::string::npos) << q.status().message();
  }
  EXPECT_NE(ParseQuery("a=1", {}).status().message().find("(it takes none)"), std::string::npos);
}

}  // namespace
}  // namespace imucal
