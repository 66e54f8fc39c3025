// A recording: the samples of one IMU log, in SI units, with what its header said.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace imucal {

// Channel order everywhere in core: accelerometer x, y, z then gyroscope x, y, z.
inline constexpr int kChannelCount = 6;
inline constexpr std::array<const char*, kChannelCount> kChannelNames = {
    "Acc_X", "Acc_Y", "Acc_Z", "Gyr_X", "Gyr_Y", "Gyr_Z"};

struct Recording {
  std::string source;  // file name, used in every message about this recording

  // channels[0..2]: specific force, m/s²; channels[3..5]: angular rate, rad/s.
  // A field left empty in the file is NaN; every channel has size() entries.
  std::array<std::vector<double>, kChannelCount> channels;
  std::vector<double> time_s;         // empty when the file has no time column
  std::vector<double> temperature_c;  // empty when the file has no temperature

  // Facts from the file's header, when it had them.
  std::string device_id;      // Xsens "DeviceId"
  std::string product_code;   // Xsens "ProductCode"
  std::optional<double> update_rate_hz;  // Xsens "Update Rate"

  std::size_t size() const { return channels[0].size(); }
};

}  // namespace imucal
