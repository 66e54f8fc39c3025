// RFC 3339 timestamps: known instants, offsets, and refusals.
#include "domain/rfc3339.h"

#include <gtest/gtest.h>

namespace imucal {
namespace {

TEST(Rfc3339Test, ParsesKnownInstants) {
  const struct {
    const char* text;
    double unix_s;
  } cases[] = {
      {"1970-01-01T00:00:00Z", 0},
      {"2000-03-01T00:00:00Z", 951868800},  // the day after a 400-year leap day
      {"2024-03-14T10:22:01Z", 1710411721},
      {"2024-03-14T11:22:01+01:00", 1710411721},
      {"2024-03-14T05:52:01.25-04:30", 1710411721.25},
      {"1969-12-31T23:59:59z", -1},
  };
  for (const auto& c : cases) {
    Result<double> t = ParseRfc3339(c.text);
    ASSERT_TRUE(t.ok()) << c.text << ": " << t.status().message();
    EXPECT_DOUBLE_EQ(*t, c.unix_s) << c.text;
  }
}

TEST(Rfc3339Test, FormatsUtcWholeSeconds) {
  EXPECT_EQ(FormatRfc3339(1710411721.9), "2024-03-14T10:22:01Z");
  EXPECT_EQ(FormatRfc3339(-1), "1969-12-31T23:59:59Z");
  EXPECT_EQ(FormatRfc3339(951782400), "2000-02-29T00:00:00Z");
}

// A due date past 9999 (a run recorded at its end, plus an interval) is written
// as 9999's last second: RFC 3339 has no five-digit year.
TEST(Rfc3339Test, WritesFourDigitYearsOnly) {
  EXPECT_EQ(FormatRfc3339(253402300799.0), "9999-12-31T23:59:59Z");
  EXPECT_EQ(FormatRfc3339(253402300799.0 + 3650 * 86400.0), "9999-12-31T23:59:59Z");
  EXPECT_EQ(FormatRfc3339(1e300, 3), "9999-12-31T23:59:59.000Z");
  EXPECT_EQ(FormatRfc3339(-1e12), "0000-01-01T00:00:00Z");
}

TEST(Rfc3339Test, FormatsMilliseconds) {
  EXPECT_EQ(FormatRfc3339(1710411721.25, 3), "2024-03-14T10:22:01.250Z");
  EXPECT_EQ(FormatRfc3339(1710411721.9999, 3), "2024-03-14T10:22:01.999Z");
  EXPECT_EQ(FormatRfc3339(-0.001, 3), "1969-12-31T23:59:59.999Z");
}

TEST(Rfc3339Test, RefusesMalformedTimesSayingWhy) {
  const struct {
    const char* text;
    const char* why;
  } cases[] = {
      {"2024-02-30T00:00:00Z", "no such date"},
      {"2023-02-29T00:00:00Z", "no such date"},
      {"2024-03-14 10:22", "the time must be hh:mm:ss"},
      {"2024-03-14T25:00:00Z", "no such time of day"},
      {"2024-03-14T10:22:01", "a time zone is required"},
      {"2024-03-14T10:22:01+0100", "the offset must be +hh:mm"},
      {"yesterday", "the date must be YYYY-MM-DD"},
      {"2024-03-14T10:22:01Zjunk", "unexpected text after the time zone"},
  };
  for (const auto& c : cases) {
    Result<double> t = ParseRfc3339(c.text);
    ASSERT_FALSE(t.ok()) << c.text;
    EXPECT_NE(t.status().message().find(c.why), std::string::npos) << t.status().message();
  }
}

}  // namespace
}  // namespace imucal
