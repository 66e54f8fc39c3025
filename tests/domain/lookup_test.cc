// If-None-Match against an ETag (RFC 9110 §13.1.2, weak comparison), case by case.
#include "domain/lookup.h"

#include <gtest/gtest.h>

namespace imucal {
namespace {

TEST(LookupTest, IfNoneMatchComparesWeaklyOverAList) {
  const std::string etag = "\"abc\"";
  const struct {
    const char* header;
    bool matches;
  } cases[] = {
      {"\"abc\"", true},          {"W/\"abc\"", true},     {"*", true},
      {"\"x\", \"abc\"", true},   {" \"x\" ,W/\"abc\" ", true},
      {"", false},                {"\"abd\"", false},      {"abc", false},
      {"\"x\", \"y\"", false},    {"W/\"ab\"", false},
  };
  for (const auto& c : cases) EXPECT_EQ(IfNoneMatch(c.header, etag), c.matches) << c.header;
}

}  // namespace
}  // namespace imucal
