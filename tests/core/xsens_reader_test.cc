// Xsens MT Manager text and named-column CSV: layouts that must parse, and malformed
// files whose errors must say what is wrong and where.
#include "core/xsens_reader.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

namespace imucal {
namespace {

constexpr const char* kLongHeader =
    "// General information:\n"
    "//  MT Manager version: 2019.0.0\n"
    "//  XDA version: 2019.0.0 build 926 rev 86925\n"
    "// Device information:\n"
    "//  DeviceId: 037003F3\n"
    "//  ProductCode: MTi-300-2A8G4\n"
    "//  Firmware revision: 1.6.0\n"
    "// Device settings:\n"
    "//  Update Rate: 400.0Hz\n"
    "//  Filter Profile: general(39.0)\n"
    "//  Option Flags: AHS Disabled\n"
    "// Device settings end\n";

Recording MustRead(const std::string& text, InputUnits units = {}) {
  Result<Recording> r = ReadXsensText(text, "f.txt", units);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r.value()) : Recording{};
}

TEST(XsensReaderTest, ReadsLongHeaderTabDelimitedExport) {
  const Recording r = MustRead(std::string(kLongHeader) +
                               "PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\n"
                               "1\t1000\t0.1\t0.2\t9.8\t0.01\t0.02\t0.03\n"
                               "2\t1025\t0.2\t0.3\t9.7\t-0.01\t-0.02\t-0.03\n");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r.device_id, "037003F3");
  EXPECT_EQ(r.product_code, "MTi-300-2A8G4");
  ASSERT_TRUE(r.update_rate_hz.has_value());
  EXPECT_DOUBLE_EQ(*r.update_rate_hz, 400.0);
  EXPECT_DOUBLE_EQ(r.channels[2][0], 9.8);
  EXPECT_DOUBLE_EQ(r.channels[5][1], -0.03);
  ASSERT_EQ(r.time_s.size(), 2u);
  EXPECT_NEAR(r.time_s[1] - r.time_s[0], 0.0025, 1e-12);
}

TEST(XsensReaderTest, ReadsShortHeaderSpaceDelimitedWithColumnsInAnyOrder) {
  const Recording r = MustRead(
      "// Start Time: Unknown\n// Update Rate: 100.0Hz\n"
      "Gyr_Z Gyr_Y Gyr_X PacketCounter Acc_Z Acc_Y Acc_X\n"
      "0.3  0.2 0.1 7 9.81 0.02 0.01\n");
  ASSERT_EQ(r.size(), 1u);
  EXPECT_DOUBLE_EQ(r.channels[0][0], 0.01);
  EXPECT_DOUBLE_EQ(r.channels[2][0], 9.81);
  EXPECT_DOUBLE_EQ(r.channels[3][0], 0.1);
  EXPECT_DOUBLE_EQ(r.channels[5][0], 0.3);
  EXPECT_DOUBLE_EQ(*r.update_rate_hz, 100.0);
  EXPECT_TRUE(r.time_s.empty());
}

TEST(XsensReaderTest, DelimitersBomCrlfAndEmptyFields) {
  struct Case {
    const char* name;
    std::string text;
  };
  const Case cases[] = {
      {"comma", "time,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z\n0,1,2,3,4,5,6\n"},
      {"semicolon", "time;ax;ay;az;gx;gy;gz\n0;1;2;3;4;5;6\n"},
      {"crlf", "Acc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\r\n1\t2\t3\t4\t5\t6\r\n"},
      {"bom", "\xEF\xBB\xBF" "Acc_X,Acc_Y,Acc_Z,Gyr_X,Gyr_Y,Gyr_Z\n1,2,3,4,5,6\n"},
      {"plus sign and exponent", "ax ay az gx gy gz\n+1 2e0 3.0 0.4e1 5 6\n"},
      {"no final newline", "ax,ay,az,gx,gy,gz\n1,2,3,4,5,6"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Recording r = MustRead(c.text);
    ASSERT_EQ(r.size(), 1u);
    for (int ch = 0; ch < kChannelCount; ++ch) EXPECT_DOUBLE_EQ(r.channels[ch][0], ch + 1);
  }
}

TEST(XsensReaderTest, EmptyFieldBetweenTabsIsAMissingValue) {
  const Recording r = MustRead(
      "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\tMag_X\n"
      "1\t\t0.2\t9.8\t0.01\t0.02\t0.03\t\n"
      "2\t0.1\t0.2\t9.8\t0.01\t0.02\t0.03\t0.5\n");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_TRUE(std::isnan(r.channels[0][0]));
  EXPECT_DOUBLE_EQ(r.channels[0][1], 0.1);
}

TEST(XsensReaderTest, ConvertsGAndDegreesPerSecondToSI) {
  const Recording r = MustRead("ax ay az gx gy gz\n0 0 1 180 0 -90\n",
                               {AccelUnit::kG, GyroUnit::kDegPerSecond});
  EXPECT_DOUBLE_EQ(r.channels[2][0], 9.80665);
  EXPECT_NEAR(r.channels[3][0], 3.14159265358979, 1e-12);
  EXPECT_NEAR(r.channels[5][0], -1.5707963267949, 1e-12);
}

TEST(XsensReaderTest, UnwrapsSampleTimeFineCounter) {
  const Recording r = MustRead(
      "SampleTimeFine ax ay az gx gy gz\n"
      "4294967200 0 0 1 0 0 0\n"
      "4 0 0 1 0 0 0\n");
  ASSERT_EQ(r.time_s.size(), 2u);
  EXPECT_NEAR(r.time_s[1] - r.time_s[0], 100e-4, 1e-9);
}

// MT Manager 2022.2's MTw2 export: header lines with trailing blanks, an Option
// Flags line, NaN in SampleTimeFine and the date columns, orientation columns.
constexpr const char* kMtw2Header =
    "// Start Time: Unknown  \n"
    "// Update Rate: 100.0Hz  \n"
    "// Filter Profile: human (46.1)  \n"
    "// Option Flags: AHS Disabled, ICC Disabled  \n"
    "// Firmware Version: 4.0.2  \n";

TEST(XsensReaderTest, NanIsAMissingSampleAndATimeColumnWithGapsIsDropped) {
  for (const char* delimiter : {"\t", " "}) {
    SCOPED_TRACE(delimiter[0] == '\t' ? "tab" : "space");
    std::string text = kMtw2Header;
    for (const char* column : {"PacketCounter", "SampleTimeFine", "Year", "Month", "Day", "Second", "Acc_X",
                               "Acc_Y", "Acc_Z", "Gyr_X", "Gyr_Y", "Gyr_Z", "Roll", "Pitch", "Yaw"}) {
      text += std::string(column) + (std::string(column) == "Yaw" ? "\n" : delimiter);
    }
    const auto row = [&](const char* counter, const char* accel_x) {
      return std::string(counter) + delimiter + "NaN" + delimiter + "NaN" + delimiter + "NaN" + delimiter +
             "NaN" + delimiter + "NaN" + delimiter + accel_x + delimiter + "-0.0132" + delimiter + "9.8112" +
             delimiter + "0.0021" + delimiter + "-0.0011" + delimiter + "0.0007" + delimiter + "0.41" + delimiter +
             "-0.39" + delimiter + "NaN\n";
    };
    const Recording r = MustRead(text + row("51400", "0.069663") + row("51401", "NaN") + row("51402", "0.069701"));
    ASSERT_EQ(r.size(), 3u);
    EXPECT_DOUBLE_EQ(r.channels[0][0], 0.069663);
    EXPECT_TRUE(std::isnan(r.channels[0][1]));
    EXPECT_EQ(r.missing[0], 1u);
    EXPECT_EQ(r.missing[2], 0u);
    EXPECT_DOUBLE_EQ(r.channels[2][2], 9.8112);
    EXPECT_TRUE(r.time_s.empty()) << "SampleTimeFine is NaN throughout";
    EXPECT_EQ(r.time_missing, 3u);
    EXPECT_DOUBLE_EQ(*r.update_rate_hz, 100.0);
  }
}

TEST(XsensReaderTest, ColumnsTheCallerDoesNotUseAreNotRead) {
  const std::string text = "SampleTimeFine\tTemperature\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\n"
                           "12:00:01\twarm\t0.1\t0.2\t9.8\t0.01\t0.02\t0.03\n";
  Result<Recording> all = ReadXsensText(text, "f.txt", {});
  ASSERT_FALSE(all.ok());
  EXPECT_NE(all.status().message().find("f.txt:2:1: column 'sampletimefine': '12:00:01' is not a finite number"),
            std::string::npos) << all.status().message();
  Result<Recording> channels = ReadXsensText(text, "f.txt", {}, {.time = ReadColumns::Time::kSkip, .temperature = false});
  ASSERT_TRUE(channels.ok()) << channels.status().message();
  EXPECT_DOUBLE_EQ(channels->channels[2][0], 9.8);
  EXPECT_TRUE(channels->time_s.empty());
  EXPECT_TRUE(channels->temperature_c.empty());
}

struct Malformed {
  const char* name;
  std::string text;
  std::string expected;  // substring the message must hold
};

const Malformed kMalformed[] = {
    {"empty file", "", "f.txt: no column-name line and no data (the file is empty)"},
    {"header only", std::string(kLongHeader), "(the file is only header lines)"},
    {"missing column",
     "Acc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\n1\t2\t3\t4\t5\n",
     "f.txt:1: no column for Gyr_Z (looked for gyr_z, gyro_z, gyrz, gz)"},
    {"missing column after long header",
     std::string(kLongHeader) + "PacketCounter\tAcc_X\tAcc_Y\tGyr_X\tGyr_Y\tGyr_Z\n",
     "f.txt:13: no column for Acc_Z"},
    {"text in a number field",
     "ax,ay,az,gx,gy,gz\n1,2,3,4,5,6\n1,2,abc,4,5,6\n",
     "f.txt:3:5: column 'Acc_Z': 'abc' is not a finite number"},
    {"nan with more", "ax ay az gx gy gz\n1 2 3 nano 5 6\n",
     "f.txt:2:7: column 'Gyr_X': 'nano' is not a finite number"},
    {"infinity", "ax ay az gx gy gz\n1 2 3 inf 5 6\n",
     "f.txt:2:7: column 'Gyr_X': 'inf' is not a finite number"},
    {"decimal comma", "ax;ay;az;gx;gy;gz\n1;2;9,81;4;5;6\n",
     "f.txt:2:5: column 'Acc_Z': '9,81' is not a finite number"},
    {"truncated row",
     "Acc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\n1\t2\t3\t4\t5\t6\n1\t2\t3\t4\n",
     "f.txt:3: row has 4 fields but the columns need 6 (a truncated row?)"},
    {"truncated last line",
     "Acc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\tMag_X\n1\t2\t3\t4\t5\t6\t7\n1\t2\t3\t4\t5\t6",
     "f.txt:3: the last row has 6 fields but the column-name line has 7 (a truncated row?)"},
    {"no data rows", "ax ay az gx gy gz\n\n", "f.txt:1: no data rows after the column-name line"},
    {"repeated column", "ax ay az Acc_X gx gy gz\n1 2 3 4 5 6 7\n",
     "f.txt:1:10: column 'Acc_X' (field 4) repeats field 1"},
    {"headerless numbers", "0.01 1 2 3\n0.02 1 2 3\n",
     "f.txt:1: no column for Acc_X"},
    {"a product code 6000 characters long",
     "// ProductCode: " + std::string(6000, 'M') + "\nax ay az gx gy gz\n1 2 3 4 5 6\n",
     "f.txt:1:17: ProductCode is 6000 bytes long; at most 64 are accepted"},
    {"a device id with a byte that is not text",
     "//  DeviceId: 0370\x01" "1A2\nax ay az gx gy gz\n1 2 3 4 5 6\n",
     "f.txt:1:19: DeviceId holds a byte that is not printable ASCII (0x01)"},
};

TEST(XsensReaderTest, MalformedFilesNameWhatAndWhere) {
  for (const Malformed& c : kMalformed) {
    SCOPED_TRACE(c.name);
    Result<Recording> r = ReadXsensText(c.text, "f.txt", {});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
    EXPECT_NE(r.status().message().find(c.expected), std::string::npos)
        << "message: " << r.status().message();
  }
}

// The text cut into pieces of `size` bytes, read piece by piece.
Result<Recording> ReadInPieces(std::string_view text, std::size_t size, ReadColumns columns = {}) {
  XsensTextReader reader("f.txt", {}, columns, text.size());
  for (std::size_t at = 0; at < text.size(); at += size) {
    if (Status s = reader.Add(text.substr(at, size)); !s.ok()) return s;
  }
  return reader.Finish();
}

void ExpectSameRecording(const Recording& a, const Recording& b) {
  ASSERT_EQ(a.size(), b.size());
  for (int c = 0; c < kChannelCount; ++c) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (std::isnan(a.channels[c][i])) {
        EXPECT_TRUE(std::isnan(b.channels[c][i])) << kChannelNames[c] << " row " << i;
      } else {
        EXPECT_EQ(a.channels[c][i], b.channels[c][i]) << kChannelNames[c] << " row " << i;
      }
    }
  }
  EXPECT_EQ(a.missing, b.missing);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.temperature_c, b.temperature_c);
  EXPECT_EQ(a.device_id, b.device_id);
  EXPECT_EQ(a.product_code, b.product_code);
  EXPECT_EQ(a.update_rate_hz, b.update_rate_hz);
}

TEST(XsensReaderTest, PiecesOfAnySizeReadAsTheWholeText) {
  // A BOM, CRLF, a long header, an empty field, NaN, a comment between rows and a
  // last line without its newline: every place a cut could fall badly.
  std::string text = "\xEF\xBB\xBF" + std::string(kLongHeader);
  text += "PacketCounter\tSampleTimeFine\tTemperature\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\r\n";
  for (int i = 0; i < 40; ++i) {
    const std::string k = std::to_string(i);
    text += k + "\t" + std::to_string(1000 + 25 * i) + "\t25." + k + "\t0.0" + k + "\t" +
            (i == 7 ? "" : "-0.2") + "\t9.80" + k + "\t" + (i == 9 ? "NaN" : "0.001") +
            "\t-1e-3\t0.00" + k + "\r\n";
    if (i == 20) text += "// a comment MT Manager did not write\r\n";
  }
  text += "40\t2000\t26\t0.1\t0.2\t9.8\t0.01\t0.02\t0.03";
  const Recording whole = MustRead(text);
  ASSERT_EQ(whole.size(), 41u);
  EXPECT_EQ(whole.missing[1], 1u);
  EXPECT_EQ(whole.missing[3], 1u);
  for (std::size_t size : {1, 2, 3, 5, 64, 333, 4096}) {
    SCOPED_TRACE("pieces of " + std::to_string(size) + " bytes");
    Result<Recording> pieces = ReadInPieces(text, size);
    ASSERT_TRUE(pieces.ok()) << pieces.status().message();
    ExpectSameRecording(whole, *pieces);
  }
}

// A text read in pieces whose rows are taken as they come: the taken rows, then
// what Finish holds, are the whole text's rows, in SI units (here from g and °/s).
TEST(XsensReaderTest, RowsTakenAsTheyAreReadAreTheWholeTextsRows) {
  std::string text = std::string(kLongHeader) + "Acc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\tTemperature\n";
  for (int i = 0; i < 500; ++i) {
    const std::string k = std::to_string(i);
    text += "0.0" + k + "\t-0.1\t1.00" + k + "\t" + (i % 50 == 3 ? "NaN" : "0.5") + "\t-" + k +
            "\t2\t25." + k + "\n";
  }
  const InputUnits units{.accel = AccelUnit::kG, .gyro = GyroUnit::kDegPerSecond};
  const Result<Recording> whole = ReadXsensText(text, "f.txt", units, {.time = ReadColumns::Time::kSkip});
  ASSERT_TRUE(whole.ok()) << whole.status().message();
  for (std::size_t size : {7, 1000, 100000}) {
    SCOPED_TRACE("pieces of " + std::to_string(size) + " bytes");
    XsensTextReader reader("f.txt", units, {.time = ReadColumns::Time::kSkip});
    Recording rows;
    const auto append = [&rows](const Recording& taken) {
      for (int c = 0; c < kChannelCount; ++c) {
        rows.channels[c].insert(rows.channels[c].end(), taken.channels[c].begin(),
                                taken.channels[c].end());
      }
      rows.temperature_c.insert(rows.temperature_c.end(), taken.temperature_c.begin(),
                                taken.temperature_c.end());
    };
    for (std::size_t at = 0; at < text.size(); at += size) {
      ASSERT_TRUE(reader.Add(std::string_view(text).substr(at, size)).ok());
      append(reader.TakeRows());
    }
    Result<Recording> rest = reader.Finish();
    ASSERT_TRUE(rest.ok()) << rest.status().message();  // every row taken is still a row
    append(*rest);
    ASSERT_EQ(rows.size(), 500u);
    for (int c = 0; c < kChannelCount; ++c) {
      for (std::size_t i = 0; i < rows.size(); ++i) {
        if (std::isnan(whole->channels[c][i])) {
          EXPECT_TRUE(std::isnan(rows.channels[c][i])) << kChannelNames[c] << " row " << i;
        } else {
          EXPECT_EQ(rows.channels[c][i], whole->channels[c][i]) << kChannelNames[c] << " row " << i;
        }
      }
    }
    EXPECT_EQ(rows.temperature_c, whole->temperature_c);
  }
  EXPECT_DOUBLE_EQ(whole->channels[2][0], 9.80665);  // 1 g
}

TEST(XsensReaderTest, ErrorsReadInPiecesNameTheSamePlace) {
  for (const Malformed& c : kMalformed) {
    SCOPED_TRACE(c.name);
    const Result<Recording> whole = ReadXsensText(c.text, "f.txt", {});
    ASSERT_FALSE(whole.ok());
    for (std::size_t size : {1, 4, 17}) {
      const Result<Recording> pieces = ReadInPieces(c.text, size);
      ASSERT_FALSE(pieces.ok());
      EXPECT_EQ(pieces.status().message(), whole.status().message()) << size << "-byte pieces";
    }
  }
}

TEST(XsensReaderTest, TimeWithoutRateIsReadOnlyWhenTheHeaderGivesNoRate) {
  const std::string rows = "SampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\n"
                           "1000\t0.1\t0.2\t9.8\t0.01\t0.02\t0.03\n"
                           "1100\t0.1\t0.2\t9.8\t0.01\t0.02\t0.03\n";
  const ReadColumns columns = {.time = ReadColumns::Time::kWithoutRate};
  Result<Recording> rated = ReadXsensText("// Update Rate: 100.0Hz\n" + rows, "f.txt", {}, columns);
  ASSERT_TRUE(rated.ok()) << rated.status().message();
  EXPECT_TRUE(rated->time_s.empty());
  EXPECT_DOUBLE_EQ(*rated->update_rate_hz, 100.0);
  Result<Recording> unrated = ReadXsensText(rows, "f.txt", {}, columns);
  ASSERT_TRUE(unrated.ok()) << unrated.status().message();
  ASSERT_EQ(unrated->time_s.size(), 2u);
  EXPECT_DOUBLE_EQ(unrated->time_s[1] - unrated->time_s[0], 0.01);
}

}  // namespace
}  // namespace imucal
