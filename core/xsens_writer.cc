// Formats Xsens MT Manager text exports.
#include "core/xsens_writer.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace imucal {
namespace {

void AppendNumber(double v, int decimals, std::string* out) {
  if (std::isnan(v)) return;
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  out->append(buf, ec == std::errc() ? end : buf);
}

}  // namespace

std::string WriteXsensText(const XsensTable& table, const XsensFormat& format) {
  std::string out;
  char rate[32];
  std::snprintf(rate, sizeof rate, "%.1fHz", table.update_rate_hz);
  if (format.long_header) {
    out += "// General information:\n";
    out += "//  MT Manager version: 2022.0.0\n";
    out += "//  XDA version: 2022.0.0 build 7085 rev 119802\n";
    out += "// Device information:\n";
    out += "//  DeviceId: " + table.device_id + "\n";
    out += "//  ProductCode: " + table.product_code + "\n";
    out += "//  Firmware revision: 1.12.0\n";
    out += "// Device settings:\n";
    out += "//  Update Rate: " + std::string(rate) + "\n";
    out += "//  Filter Profile: General(11.0)\n";
    out += "//  Option Flags: AHS Disabled, ICC Disabled\n";
    out += "// Device settings end\n";
  } else {
    out += "// Start Time: Unknown\n";
    out += "// Update Rate: " + std::string(rate) + "\n";
    out += "// Filter Profile: General(11.0)\n";
    out += "// Option Flags: AHS Disabled, ICC Disabled\n";
    out += "// Firmware Version: 1.12.0\n";
  }
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    if (c) out += format.delimiter;
    out += table.columns[c].name;
  }
  out += '\n';
  const std::size_t rows = table.columns.empty() ? 0 : table.columns[0].values.size();
  out.reserve(out.size() + rows * table.columns.size() * 11);
  for (std::size_t i = 0; i < rows; ++i) {
    for (std::size_t c = 0; c < table.columns.size(); ++c) {
      if (c) out += format.delimiter;
      AppendNumber(table.columns[c].values[i], table.columns[c].decimals, &out);
    }
    out += '\n';
  }
  return out;
}

XsensTable TableFromRecording(const Recording& rec) {
  XsensTable table;
  table.device_id = rec.device_id;
  table.product_code = rec.product_code;
  table.update_rate_hz = rec.update_rate_hz.value_or(0);
  XsensColumn counter{"PacketCounter", {}, 0};
  for (std::size_t i = 0; i < rec.size(); ++i) counter.values.push_back(double(i % 65536));
  table.columns.push_back(std::move(counter));
  if (!rec.time_s.empty()) {
    XsensColumn ticks{"SampleTimeFine", {}, 0};
    for (double t : rec.time_s) ticks.values.push_back(std::fmod(std::round(t * 1e4), 4294967296.0));
    table.columns.push_back(std::move(ticks));
  }
  for (int c = 0; c < kChannelCount; ++c) {
    table.columns.push_back({kChannelNames[c], rec.channels[c], 6});
  }
  if (!rec.temperature_c.empty()) table.columns.push_back({"Temperature", rec.temperature_c, 2});
  return table;
}

}  // namespace imucal
