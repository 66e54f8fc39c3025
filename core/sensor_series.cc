// Format detection and the Xsens branch of ReadSensorText.
#include "core/sensor_series.h"

#include "core/xsens_reader.h"

namespace imucal {
namespace {

// The first line that is neither blank nor a comment ("#", "//") holds only
// numbers and blanks.
bool LooksTriaxial(std::string_view text) {
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos) continue;
    line = line.substr(first);
    if (line[0] == '#' || line.substr(0, 2) == "//") continue;
    return line.find_first_not_of("0123456789+-.eE \t\r") == std::string_view::npos;
  }
  return true;  // empty: the triaxial reader says so
}

}  // namespace

Result<TriaxialSeries> ReadSensorText(std::string_view text, const std::string& source,
                                      Sensor sensor, double to_si) {
  if (LooksTriaxial(text)) return ReadTriaxialText(text, source, to_si);
  Result<Recording> recording = ReadXsensText(text, source, {});
  if (!recording.ok()) return recording.status();
  TriaxialSeries out;
  out.source = source;
  out.device_id = recording->device_id;
  out.mean_temperature_c = recording->mean_temperature_c();
  const int first = sensor == Sensor::kAccelerometer ? 0 : 3;
  for (int a = 0; a < 3; ++a) {
    out.axes[a] = std::move(recording->channels[first + a]);
    for (double& v : out.axes[a]) v *= to_si;
  }
  if (!recording->time_s.empty()) {
    out.time_s = std::move(recording->time_s);
  } else if (recording->update_rate_hz && *recording->update_rate_hz > 0) {
    for (std::size_t i = 0; i < out.axes[0].size(); ++i) {
      out.time_s.push_back(static_cast<double>(i) / *recording->update_rate_hz);
    }
  } else {
    return Status::InvalidInput(source + ": " + recording->no_times() + " and no update rate in the "
                                "header: the multi-position method needs the sample times");
  }
  return out;
}

}  // namespace imucal
