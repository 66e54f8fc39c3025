// Statistics of one static pose: per-channel means after outlier removal, and motion checks.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/option_bounds.h"
#include "core/orientation.h"
#include "core/recording.h"
#include "core/status.h"
#include "core/units.h"
#include "core/xsens_reader.h"

namespace imucal {

// Estimates that may be below zero, so that the poses of a test pool without bias.
struct BiasWalkEstimate {
  double k2 = 0;  // the levels weighted as the fitted model says
  // Weighted as white noise alone says: no bias when there is no walk, and the
  // standard deviation it then has. What tells a walk from none.
  double k2_test = 0, k2_test_sd = 0;
};

struct ChannelSummary {
  double mean = 0;                     // SI: m/s² or rad/s
  std::optional<double> std;           // sample standard deviation of the kept samples
  std::optional<std::size_t> samples;  // kept samples
  std::size_t outliers_removed = 0;
  std::size_t missing = 0;             // samples the file did not have (empty or NaN)
  std::optional<double> std_error;     // standard error of the mean
  // A bias random walk's K², (unit)²/s: how fast the bias's variance grows, from
  // the recording's Allan variance at batch lengths T/64 to T/2 less its white
  // noise. Missing without a sample rate, for fewer than 640 samples, or for
  // samples that never change.
  std::optional<BiasWalkEstimate> bias_walk;
};

// One pose: computed from a Recording, or sent by a lab that already averages
// (then std, samples and std_error may be missing).
struct PositionSummary {
  std::string file;                  // the recording's name, for messages
  std::optional<Orientation> label;  // the pose the client says this is; checked
  std::string device_id;             // from the file header, when it had one
  std::string product_code;          // likewise ("MTi-G-710"): the device's model
  std::size_t rows = 0;              // samples in the file (0 for client summaries)
  std::array<ChannelSummary, kChannelCount> channels;
  std::optional<double> temperature_c;  // mean of the file's temperature, when it has one
  // When the recording gives them: the first sample's time on the file's clock
  // (SampleTimeFine or a time column, seconds), and the recording's length (from
  // its times or its update rate).
  std::optional<double> start_s;
  std::optional<double> duration_s;

  Eigen::Vector3d accel_mean() const;
  Eigen::Vector3d gyro_mean() const;
};

struct SummaryOptions {
  static constexpr Bounds kOutlierThresholdBounds{0, 100};
  double outlier_threshold = 2.5;       // Z-score limit of the seed; 0 disables
  std::size_t min_samples = 10;         // kept samples needed in every channel
  double max_motion_deg = 2.0;          // largest change of the gravity direction
  double max_rate_rad_s = 0.1;          // largest mean rate over any window
  double max_accel_norm_std_m_s2 = 0.5; // largest spread of |f| (shaking)
  double min_temperature_c = -60, max_temperature_c = 130;  // plausible IMU temperatures

  Status Check() const;  // outlier_threshold within its bounds
};

// Filters each channel (ZScoreFilter), averages it, and rejects a recording that
// is not one static pose: the direction of the specific force or the rate moved
// between windows of the recording, or |f| spread too much. The standard error of
// each mean is by non-overlapping batch means (20 batches in sample order), which
// stays honest when slow bias drift makes samples correlated; σ/√n when fewer
// than 200 samples are kept. Each channel's bias walk is estimated beside it
// (ChannelSummary::bias_walk) for the uncertainty of a test whose poses
// were recorded minutes apart.
Result<PositionSummary> SummarizePosition(const Recording& recording,
                                          const SummaryOptions& options);

// What every pose summary must be, from a recording or sent by a lab (the same
// bounds for both): finite means; a gyroscope mean within max_rate_rad_s (a
// static pose does not turn; a larger one is likely deg/s declared as rad/s);
// standard deviations that are finite, not negative, and within what a still IMU
// shows (max_accel_norm_std_m_s2 per accelerometer axis, max_rate_rad_s per
// gyroscope axis); at least min_samples samples where a count is given; a
// temperature, where given, within the plausible range. Errors
// (kInvalidInput) name the file (or positions[i]) and the field.
Status CheckSummary(const PositionSummary& summary, const SummaryOptions& options);

// One recording's text as handed to core, with the pose a client says it is: held
// in memory (the service's uploads), or read piece by piece where `read` is set (a
// file on disk, which then is never held whole).
struct RecordingText {
  using PieceSink = std::function<Status(std::string_view piece)>;
  std::string name;                  // for messages, and kept as PositionSummary::file
  std::string_view text;             // must outlive the call
  std::optional<Orientation> label;  // checked against the data by the calibration
  // Hands the text to the sink in pieces, from its start at every call; its errors
  // (and the sink's first) end the reading.
  std::function<Status(const PieceSink&)> read = nullptr;
  std::size_t size = 0;              // with `read`: the text's size in bytes

  // The text through the reader `make(size)` gives (one of core's text readers:
  // Add each piece, then Finish).
  template <typename MakeReader>
  auto ReadWith(const MakeReader& make) const -> decltype(make(std::size_t{}).Finish()) {
    auto reader = make(read ? size : text.size());
    const Status s = read ? read([&](std::string_view piece) { return reader.Add(piece); })
                          : reader.Add(text);
    if (!s.ok()) return s;
    return reader.Finish();
  }
};

// Reads and summarizes every recording, one worker thread per core: `read(i,
// columns)` gives recording i with at least `columns` (the CLI reads a file piece
// by piece, the service a text it holds). Summaries come back in the input order;
// the first failing recording's error is returned.
using RecordingRead = std::function<Result<Recording>(std::size_t index, ReadColumns columns)>;
Result<std::vector<PositionSummary>> SummarizeRecordings(std::size_t count, const RecordingRead& read,
                                                         const SummaryOptions& options);

// The same for texts in memory (ReadXsensText), each summary with its label.
Result<std::vector<PositionSummary>> SummarizeRecordings(const std::vector<RecordingText>& inputs,
                                                         const InputUnits& units,
                                                         const SummaryOptions& options);

}  // namespace imucal
