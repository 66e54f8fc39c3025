// "t x y z" files: the real imu_tk Xsens recording, and malformed input.
#include "core/triaxial_reader.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/file_helpers.h"

namespace imucal {
namespace {

using imucal::testing::Slurp;

TEST(TriaxialReaderTest, ReadsRealImuTkAccelerometerRecording) {
  std::string path;
  ASSERT_NO_FATAL_FAILURE(testing::SharedData("imu_tk/xsens_acc.mat", &path));
  const std::string text = Slurp(path);
  Result<TriaxialSeries> r = ReadTriaxialText(text, path, 1.0);
  ASSERT_TRUE(r.ok()) << r.status().message();
  // The data README: 51175 rows at about 100 Hz, counts around 32768, +Z up first.
  ASSERT_EQ(r->size(), 51175u);
  EXPECT_DOUBLE_EQ(r->time_s[0], 2.984e-02);
  EXPECT_DOUBLE_EQ(r->axes[0][0], 33108);
  EXPECT_DOUBLE_EQ(r->axes[2][0], 36429);
  const double seconds = r->time_s.back() - r->time_s.front();
  EXPECT_NEAR(r->size() / seconds, 100, 1);
  // +Z up in the initial static period: z carries gravity, x and y little.
  EXPECT_GT(r->axes[2][100] - 32768, 3000);
  EXPECT_LT(std::abs(r->axes[0][100] - 32768), 1000);
  EXPECT_LT(std::abs(r->axes[1][100] - 32768), 1000);
}

TEST(TriaxialReaderTest, ScalesAxesButNotTime) {
  Result<TriaxialSeries> r = ReadTriaxialText("# comment\n0.5 1 2 3\n\n1.0 4 5 6\n", "s", 2.0);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_DOUBLE_EQ(r->time_s[1], 1.0);
  EXPECT_DOUBLE_EQ(r->axes[2][1], 12.0);
}

TEST(TriaxialReaderTest, MalformedRowsNameLineAndColumn) {
  const struct {
    const char* text;
    const char* expected;
  } cases[] = {
      {"", "s: no data rows (expected lines of t x y z)"},
      {"0 1 2 3\n0.1 1 2\n", "s:2: row has 3 fields, expected 4"},
      {"0 1 2 3\n0.1 1 x 3\n", "s:2:7: field y: 'x' is not a finite number"},
      {"0 1 2 3 4\n", "s:1:9: more than 4 fields"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    Result<TriaxialSeries> r = ReadTriaxialText(c.text, "s", 1.0);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find(c.expected), std::string::npos) << r.status().message();
  }
}

TEST(TriaxialReaderTest, WrittenTextReadsBackToNineDigits) {
  TriaxialSeries s;
  s.time_s = {0.0, 0.0099999, 1234.56789};
  s.axes = {std::vector<double>{33108, -1.234567891e-5, 9.80665},
            std::vector<double>{0, 1e300, -7.5}, std::vector<double>{3.14159265358979, 2, -0.0}};
  Result<TriaxialSeries> back = ReadTriaxialText(WriteTriaxialText(s), "w.txt", 1);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(back->time_s[i], s.time_s[i], 5e-7);
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(back->axes[a][i], s.axes[a][i], 1e-8 * std::abs(s.axes[a][i])) << a << " " << i;
    }
  }
}

}  // namespace
}  // namespace imucal
