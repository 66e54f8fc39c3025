// Writer of Xsens MT Manager text exports, the format ReadXsensText reads.
#pragma once

#include <string>
#include <vector>

#include "core/recording.h"

namespace imucal {

struct XsensColumn {
  std::string name;            // e.g. "Acc_X"
  std::vector<double> values;  // NaN is written as an empty field
  int decimals = 6;            // 0 writes integers (PacketCounter, SampleTimeFine)
};

struct XsensTable {
  std::string device_id;         // written in the long header
  std::string product_code;
  double update_rate_hz = 100;
  std::vector<XsensColumn> columns;  // all of one length
};

struct XsensFormat {
  char delimiter = '\t';   // '\t', ' ', ',' or ';'
  bool long_header = true; // the 12-line "//  DeviceId:" header; else "// Update Rate:"
};

std::string WriteXsensText(const XsensTable& table, const XsensFormat& format);

// PacketCounter, SampleTimeFine (when the recording has times), Acc_*, Gyr_* and
// Temperature (when present), in SI units.
XsensTable TableFromRecording(const Recording& recording);

}  // namespace imucal
