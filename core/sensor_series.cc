// Format detection and the Xsens branch of the sensor readers.
#include "core/sensor_series.h"

#include <optional>

#include "core/xsens_reader.h"

namespace imucal {
namespace {

// Whether the first line that is neither blank nor a comment ("#", "//") holds
// only numbers and blanks; nullopt while that line is not whole yet and more of
// the text may come (`whole` false).
std::optional<bool> LooksTriaxial(std::string_view text, bool whole) {
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) {
      if (!whole) return std::nullopt;
      end = text.size();
    }
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string_view::npos) continue;
    line = line.substr(first);
    if (line[0] == '#' || line.substr(0, 2) == "//") continue;
    return line.find_first_not_of("0123456789+-.eE \t\r") == std::string_view::npos;
  }
  if (!whole) return std::nullopt;
  return true;  // empty: the triaxial reader says so
}

// One sensor's axes of an Xsens recording, with its times.
Result<TriaxialSeries> SensorOf(Recording recording, Sensor sensor, double to_si) {
  TriaxialSeries out;
  out.source = recording.source;
  out.device_id = recording.device_id;
  out.mean_temperature_c = recording.mean_temperature_c();
  const int first = sensor == Sensor::kAccelerometer ? 0 : 3;
  for (int a = 0; a < 3; ++a) {
    out.axes[a] = std::move(recording.channels[first + a]);
    for (double& v : out.axes[a]) v *= to_si;
  }
  if (!recording.time_s.empty()) {
    out.time_s = std::move(recording.time_s);
  } else if (recording.update_rate_hz && *recording.update_rate_hz > 0) {
    for (std::size_t i = 0; i < out.axes[0].size(); ++i) {
      out.time_s.push_back(static_cast<double>(i) / *recording.update_rate_hz);
    }
  } else {
    return Status::InvalidInput(out.source + ": " + recording.no_times() + " and no update rate in "
                                "the header: the multi-position method needs the sample times");
  }
  return out;
}

}  // namespace

struct SensorTextReader::State {
  std::string source;
  Sensor sensor;
  double to_si;
  std::size_t size_hint;
  std::string pending;  // the text until the reader is chosen
  std::optional<TriaxialTextReader> triaxial;
  std::optional<XsensTextReader> xsens;

  bool chosen() const { return triaxial || xsens; }
  Status Choose(bool looks_triaxial) {
    if (looks_triaxial) {
      triaxial.emplace(source, to_si, size_hint);
    } else {
      xsens.emplace(source, InputUnits{}, ReadColumns{}, size_hint);
    }
    const std::string text = std::move(pending);
    pending.clear();
    return Feed(text);
  }
  Status Feed(std::string_view piece) { return triaxial ? triaxial->Add(piece) : xsens->Add(piece); }
};

SensorTextReader::SensorTextReader(const std::string& source, Sensor sensor, double to_si,
                                   std::size_t size_hint)
    : state_(std::make_unique<State>(State{source, sensor, to_si, size_hint, {}, {}, {}})) {}

SensorTextReader::SensorTextReader(SensorTextReader&&) noexcept = default;
SensorTextReader::~SensorTextReader() = default;

Status SensorTextReader::Add(std::string_view piece) {
  State& s = *state_;
  if (s.chosen()) return s.Feed(piece);
  s.pending.append(piece);
  // Only a newline can complete the line that decides.
  if (piece.find('\n') == std::string_view::npos) return Status::Ok();
  const std::optional<bool> looks_triaxial = LooksTriaxial(s.pending, false);
  return looks_triaxial ? s.Choose(*looks_triaxial) : Status::Ok();
}

Result<TriaxialSeries> SensorTextReader::Finish() {
  State& s = *state_;
  if (!s.chosen()) {
    if (Status c = s.Choose(*LooksTriaxial(s.pending, true)); !c.ok()) return c;
  }
  if (s.triaxial) return s.triaxial->Finish();
  Result<Recording> recording = s.xsens->Finish();
  if (!recording.ok()) return recording.status();
  return SensorOf(std::move(recording.value()), s.sensor, s.to_si);
}

Result<TriaxialSeries> ReadSensorText(std::string_view text, const std::string& source,
                                      Sensor sensor, double to_si) {
  SensorTextReader reader(source, sensor, to_si, text.size());
  if (Status s = reader.Add(text); !s.ok()) return s;
  return reader.Finish();
}

}  // namespace imucal
