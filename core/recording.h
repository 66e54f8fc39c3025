// A recording: the samples of one IMU log, in SI units, with what its header said.
#pragma once

#include <array>
#include <cmath>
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
  // A field left empty in the file, or NaN, is a missing sample (NaN); every
  // channel has size() entries.
  std::array<std::vector<double>, kChannelCount> channels;
  std::array<std::size_t, kChannelCount> missing = {};  // missing samples per channel
  // Empty when the file has no time column, or one with missing values
  // (time_missing of them), whose times are unknown.
  std::vector<double> time_s;
  std::size_t time_missing = 0;
  // Empty when the file has no temperature; a missing reading is NaN.
  std::vector<double> temperature_c;

  // Facts from the file's header, when it had them.
  std::string device_id;      // Xsens "DeviceId"
  std::string product_code;   // Xsens "ProductCode"
  std::optional<double> update_rate_hz;  // Xsens "Update Rate"

  std::size_t size() const { return channels[0].size(); }

  // Why time_s is empty, for messages: "no time column", or how many values the
  // dropped one lacked.
  std::string no_times() const {
    return time_missing > 0 ? "the time column has " + std::to_string(time_missing) +
                                  " missing values (NaN or empty)"
                            : "no time column";
  }

  // The mean of the temperature readings present; nullopt without any.
  std::optional<double> mean_temperature_c() const {
    double sum = 0;
    std::size_t n = 0;
    for (double t : temperature_c) {
      if (std::isnan(t)) continue;
      sum += t;
      ++n;
    }
    return n > 0 ? std::optional<double>(sum / n) : std::nullopt;
  }
};

}  // namespace imucal
