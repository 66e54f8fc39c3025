// Run ids, pages and cursors, case by case.
#include "http/paging.h"

#include <gtest/gtest.h>

namespace imucal {
namespace {

TEST(PagingTest, RunIdsAreDecimalDigitsOnly) {
  EXPECT_EQ(ParseWholeNumber("1"), 1);
  EXPECT_EQ(ParseWholeNumber("000042"), 42);
  // 18 digits, exactly: through a double the last digits would be lost.
  EXPECT_EQ(ParseWholeNumber("123456789012345678"), 123456789012345678);
  for (const char* bad : {"", "-1", "+1", "1.0", "1e3", " 1", "0x10", "1234567890123456789", "abc"}) {
    EXPECT_EQ(ParseWholeNumber(bad), std::nullopt) << bad;
  }
}

TEST(PagingTest, ALimitIsAWholeNumberWithinTheMaximum) {
  EXPECT_EQ(ReadPage({}, 100)->limit, 20);
  EXPECT_EQ(ReadPage({{"limit", "100"}}, 100)->limit, 100);
  EXPECT_EQ(ReadPage({{"cursor", "x"}}, 100)->cursor, "x");
  for (const char* bad : {"0", "101", "-5", "2.5", "ten", ""}) {
    Result<PageRequest> p = ReadPage({{"limit", bad}}, 100);
    ASSERT_FALSE(p.ok()) << bad;
    EXPECT_NE(p.status().message().find("must be a whole number from 1 to 100"), std::string::npos);
  }
}

TEST(PagingTest, CursorsComeBackExactly) {
  StoredRun run;
  run.run_id = 123456789012345;
  run.recorded_at_unix_s = 1710411721.123456789;
  Result<RunCursor> back = DecodeRunCursor(EncodeRunCursor(run));
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->run_id, run.run_id);
  EXPECT_EQ(back->recorded_at_unix_s, run.recorded_at_unix_s);  // bit for bit
  for (const char* bad : {"", "7", ":1", "7:", "x:1", "7:abc", "7:1x", "7:inf", "7:nan"}) {
    Result<RunCursor> c = DecodeRunCursor(bad);
    ASSERT_FALSE(c.ok()) << bad;
    EXPECT_NE(c.status().message().find("is not a cursor this server returned"), std::string::npos);
  }
}

}  // namespace
}  // namespace imucal
