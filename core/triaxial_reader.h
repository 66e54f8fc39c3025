// Reader and writer of one sensor's whitespace-separated "t x y z" file (the layout of
// imu_tk's data).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"

namespace imucal {

// One sensor's samples: time in seconds and three axes, each multiplied by the
// factor given to the reader (1 for SI input or raw ADC counts).
struct TriaxialSeries {
  std::string source;
  std::string device_id;  // an Xsens export's DeviceId header (ReadSensorText); else empty
  std::vector<double> time_s;
  std::array<std::vector<double>, 3> axes;
  // The mean of an Xsens export's Temperature column (ReadSensorText); else none.
  std::optional<double> mean_temperature_c;

  std::size_t size() const { return time_s.size(); }
};

// Parses `text`: one sample per line, four numbers separated by blanks (time in
// seconds, x, y, z); blank lines and lines starting with '#' or "//" are skipped.
// Each x, y, z is multiplied by `to_si`. Errors name the source, line and column.
Result<TriaxialSeries> ReadTriaxialText(std::string_view text, const std::string& source,
                                        double to_si);

// The same reader for a text that arrives in pieces of any size (a file read
// through a reused buffer): Add each piece in order, then Finish once.
// `size_hint`, the text's whole size when known (else 0), sizes the columns once.
class TriaxialTextReader {
 public:
  TriaxialTextReader(const std::string& source, double to_si, std::size_t size_hint = 0);
  TriaxialTextReader(TriaxialTextReader&&) noexcept;
  ~TriaxialTextReader();

  // The first error (it names the line) ends the text: Add and Finish return it again.
  Status Add(std::string_view piece);
  Result<TriaxialSeries> Finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// The text ReadTriaxialText reads back: "t x y z" per line, time to 1 µs, axes to
// 9 significant digits.
std::string WriteTriaxialText(const TriaxialSeries& series);

}  // namespace imucal
