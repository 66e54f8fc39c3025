// One sensor's samples (accelerometer or gyroscope) from either reader: a "t x y z"
// file or an Xsens export / named-column CSV, whichever the text is.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "core/status.h"
#include "core/triaxial_reader.h"

namespace imucal {

enum class Sensor { kAccelerometer, kGyroscope };

// A text whose first line that is not blank or a comment holds anything but
// numbers is read by ReadXsensText (its time column, else its update rate, gives
// the times; Acc_* or Gyr_* the axes), any other by ReadTriaxialText. Readings are
// multiplied by `to_si` (1 for SI input or ADC counts).
Result<TriaxialSeries> ReadSensorText(std::string_view text, const std::string& source,
                                      Sensor sensor, double to_si);

// The same for a text that arrives in pieces of any size: the pieces are held
// only until that first line is whole, then go to the reader it chose. Add each
// piece in order, then Finish once; `size_hint` is the text's size when known.
class SensorTextReader {
 public:
  SensorTextReader(const std::string& source, Sensor sensor, double to_si,
                   std::size_t size_hint = 0);
  SensorTextReader(SensorTextReader&&) noexcept;
  ~SensorTextReader();

  Status Add(std::string_view piece);
  Result<TriaxialSeries> Finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace imucal
