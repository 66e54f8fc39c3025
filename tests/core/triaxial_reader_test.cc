// "t x y z" files: the real imu_tk Xsens recording, and malformed input.
#include "core/triaxial_reader.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/sensor_series.h"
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

// Reads `text` in pieces of `size` bytes with `reader`, then finishes it.
template <typename Reader>
Result<TriaxialSeries> InPieces(Reader reader, std::string_view text, std::size_t size) {
  for (std::size_t at = 0; at < text.size(); at += size) {
    if (Status s = reader.Add(text.substr(at, size)); !s.ok()) return s;
  }
  return reader.Finish();
}

void ExpectSameSeries(const TriaxialSeries& a, const TriaxialSeries& b) {
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.axes, b.axes);
  EXPECT_EQ(a.device_id, b.device_id);
}

TEST(TriaxialReaderTest, PiecesOfAnySizeReadAsTheWholeText) {
  std::string path;
  ASSERT_NO_FATAL_FAILURE(testing::SharedData("imu_tk/xsens_acc.mat", &path));
  const std::string real = Slurp(path).substr(0, 20000);
  const std::string text = "# a header\r\n\n" + real.substr(0, real.rfind('\n') + 1) + "9 1 2 3";
  Result<TriaxialSeries> whole = ReadTriaxialText(text, "s", 2.0);
  ASSERT_TRUE(whole.ok()) << whole.status().message();
  EXPECT_EQ(whole->time_s.back(), 9);
  for (std::size_t size : {1, 2, 7, 100, 4096}) {
    SCOPED_TRACE("pieces of " + std::to_string(size) + " bytes");
    Result<TriaxialSeries> pieces = InPieces(TriaxialTextReader("s", 2.0, text.size()), text, size);
    ASSERT_TRUE(pieces.ok()) << pieces.status().message();
    ExpectSameSeries(*whole, *pieces);
  }
  const std::string bad = text.substr(0, 5000) + "0.1 1 x 3\n";
  Result<TriaxialSeries> bad_whole = ReadTriaxialText(bad, "s", 1.0);
  Result<TriaxialSeries> bad_pieces = InPieces(TriaxialTextReader("s", 1.0), bad, 3);
  ASSERT_FALSE(bad_whole.ok());
  ASSERT_FALSE(bad_pieces.ok());
  EXPECT_EQ(bad_pieces.status().message(), bad_whole.status().message());
}

TEST(SensorTextReaderTest, ChoosesTheReaderOnceTheFirstDataLineIsWhole) {
  // An Xsens export whose header is longer than the pieces, and a "t x y z" file.
  const std::string xsens =
      "// DeviceId: 037003F3\n// Update Rate: 100.0Hz\n// a comment longer than a piece\n"
      "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\n"
      "1\t0.1\t0.2\t9.8\t0.01\t0.02\t0.03\n2\t0.2\t0.3\t9.7\t-0.01\t-0.02\t-0.03\n";
  const std::string triaxial = "// t x y z\n0.00 1 2 3\n0.01 4 5 6\n";
  for (const std::string& text : {xsens, triaxial}) {
    Result<TriaxialSeries> whole = ReadSensorText(text, "s", Sensor::kGyroscope, 2.0);
    ASSERT_TRUE(whole.ok()) << whole.status().message();
    ASSERT_EQ(whole->size(), 2u);
    for (std::size_t size : {1, 5, 16}) {
      SCOPED_TRACE("pieces of " + std::to_string(size) + " bytes");
      Result<TriaxialSeries> pieces =
          InPieces(SensorTextReader("s", Sensor::kGyroscope, 2.0, text.size()), text, size);
      ASSERT_TRUE(pieces.ok()) << pieces.status().message();
      ExpectSameSeries(*whole, *pieces);
    }
  }
  Result<TriaxialSeries> x = ReadSensorText(xsens, "s", Sensor::kGyroscope, 2.0);
  EXPECT_EQ(x->device_id, "037003F3");
  EXPECT_DOUBLE_EQ(x->axes[2][1], -0.06);
  EXPECT_DOUBLE_EQ(x->time_s[1], 0.01);
}

}  // namespace
}  // namespace imucal
