// Per-channel statistics and the static-pose checks of one recording.
#include "core/position_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>
#include <utility>

#include <Eigen/Geometry>

#include "core/messages.h"
#include "core/outliers.h"
#include "core/parallel.h"
#include "core/units.h"
#include "core/xsens_reader.h"

namespace imucal {
namespace {

using text::Format;

constexpr std::size_t kBatches = 20;
constexpr std::size_t kMotionWindows = 10;

// "12.0–18.0 s" from the time column, else "samples 1200–1800".
std::string Span(const Recording& rec, std::size_t begin, std::size_t end) {
  if (!rec.time_s.empty() && std::isfinite(rec.time_s[begin]) &&
      std::isfinite(rec.time_s[end - 1])) {
    const double t0 = rec.time_s.front();
    return Format("%.1f-%.1f s", rec.time_s[begin] - t0, rec.time_s[end - 1] - t0);
  }
  if (rec.update_rate_hz) {
    return Format("%.1f-%.1f s", begin / *rec.update_rate_hz, (end - 1) / *rec.update_rate_hz);
  }
  return Format("samples %.0f-%.0f", double(begin + 1), double(end));
}

constexpr std::size_t kWalkBatches = 64;  // the finest batches of the bias-walk estimate

// What one pass over a filtered channel gathers: the kept samples' count and
// moments (shifted by a value near their mean, for precision) over each of
// kBatches consecutive batches (motion windows are pairs of them), the same sums
// over kWalkBatches batches, and the squares of successive kept samples'
// differences (white noise, which a walk hardly touches from sample to sample).
struct ChannelPass {
  double shift = 0;
  std::array<std::size_t, kBatches> n{};
  std::array<double, kBatches> s1{}, s2{};
  std::array<std::size_t, kWalkBatches> walk_n{};
  std::array<double, kWalkBatches> walk_s1{};
  std::size_t differences = 0;
  double difference_ss = 0;

  ChannelPass(const std::vector<double>& x, const std::vector<std::uint8_t>& kept, double shift_)
      : shift(shift_) {
    for (std::size_t b = 0; b < kBatches; ++b) {
      for (std::size_t i = x.size() * b / kBatches; i < x.size() * (b + 1) / kBatches; ++i) {
        const double d = kept[i] ? x[i] - shift : 0;
        n[b] += kept[i];
        s1[b] += d;
        s2[b] += d * d;
      }
    }
    for (std::size_t b = 0; b < kWalkBatches; ++b) {
      for (std::size_t i = x.size() * b / kWalkBatches; i < x.size() * (b + 1) / kWalkBatches;
           ++i) {
        if (!kept[i]) continue;
        ++walk_n[b];
        walk_s1[b] += x[i] - shift;
        if (i > 0 && kept[i - 1]) {
          ++differences;
          difference_ss += (x[i] - x[i - 1]) * (x[i] - x[i - 1]);
        }
      }
    }
  }
  std::size_t count() const { return Sum(n); }
  double mean() const { return shift + Sum(s1) / count(); }
  // Mean of batches [first, last); NaN when none of their samples was kept.
  double BatchMean(std::size_t first, std::size_t last) const {
    std::size_t k = 0;
    double sum = 0;
    for (std::size_t b = first; b < last; ++b) {
      k += n[b];
      sum += s1[b];
    }
    return k ? shift + sum / k : std::nan("");
  }
  template <typename T>
  static T Sum(const std::array<T, kBatches>& a) {
    T total = 0;
    for (T v : a) total += v;
    return total;
  }
};

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kRadPerDeg;
}

// Standard error of the mean by non-overlapping batch means, which stays honest
// when slow bias drift makes samples correlated; σ/√n when fewer than 200 samples
// are kept (too few for 20 batches of 10).
double StdError(const ChannelPass& pass, double sample_std) {
  const std::size_t n = pass.count();
  if (n < kBatches * 10) return sample_std / std::sqrt(double(n));
  double sum = 0, ss = 0;
  std::size_t batches = 0;
  for (std::size_t b = 0; b < kBatches; ++b) {
    if (pass.n[b] == 0) continue;
    const double m = pass.s1[b] / pass.n[b];
    sum += m;
    ss += m * m;
    ++batches;
  }
  const double bm = sum / batches;
  return std::sqrt(std::max(0.0, (ss - batches * bm * bm) / (batches - 1)) / batches);
}

// K² of a bias random walk (σ²(τ) = σ_w²/n + K²τ/3, IEEE Std 952 Annex C): at
// 64, 32, 16, 8, 4 and 2 batches of length τ, the Allan variance of the batch
// means less what the white noise σ_w² (from successive samples) gives them,
// times 3/τ; the levels weighted by their inverse variance, 2σ⁴(τ)/pairs scaled to
// K², with σ²(τ) from the model (iterated from K² = 0, so that no level's own
// scatter weights it); and the same with the white noise's weights alone, with
// its standard deviation. nullopt for a recording too short for 10 samples a
// batch, or one whose samples never change.
std::optional<BiasWalkEstimate> EstimateWalk(const ChannelPass& pass, std::size_t rows,
                                         double duration_s) {
  if (rows < kWalkBatches * 10 || pass.differences < 2) return std::nullopt;
  const double white = pass.difference_ss / (2.0 * pass.differences);
  if (!(white > 0)) return std::nullopt;  // a channel that never changes: nothing to weigh by
  struct Level {
    double tau_s, k2, pairs, white_part;
  };
  std::vector<Level> levels;
  for (std::size_t batches = kWalkBatches; batches >= 2; batches /= 2) {
    const std::size_t group = kWalkBatches / batches;
    double excess = 0, pairs = 0, white_part = 0;
    double previous_mean = 0;
    std::size_t previous_n = 0;
    for (std::size_t b = 0; b < batches; ++b) {
      std::size_t n = 0;
      double s1 = 0;
      for (std::size_t g = b * group; g < (b + 1) * group; ++g) {
        n += pass.walk_n[g];
        s1 += pass.walk_s1[g];
      }
      if (n > 0 && previous_n > 0) {
        const double d = s1 / n - previous_mean;
        const double white_of_pair = white * (1.0 / n + 1.0 / previous_n) / 2;
        excess += d * d / 2 - white_of_pair;
        white_part += white_of_pair;
        ++pairs;
      }
      if (n > 0) previous_mean = s1 / n;
      previous_n = n;
    }
    if (pairs == 0) continue;
    const double tau_s = duration_s / batches;
    levels.push_back({tau_s, 3 * (excess / pairs) / tau_s, pairs, white_part / pairs});
  }
  if (levels.empty()) return std::nullopt;
  const auto combine = [&](double k2_model) {
    double sum = 0, weights = 0;
    for (const Level& l : levels) {
      const double model = l.white_part + std::max(k2_model, 0.0) * l.tau_s / 3;
      const double w = l.pairs * l.tau_s * l.tau_s / (18 * model * model);  // 1/var of l.k2
      sum += w * l.k2;
      weights += w;
    }
    return std::pair<double, double>{sum / weights, 1 / std::sqrt(weights)};
  };
  BiasWalkEstimate e;
  std::tie(e.k2_test, e.k2_test_sd) = combine(0);
  e.k2 = e.k2_test;
  for (int iteration = 0; iteration < 2; ++iteration) e.k2 = combine(e.k2).first;
  return e;
}

}  // namespace

Eigen::Vector3d PositionSummary::accel_mean() const {
  return {channels[0].mean, channels[1].mean, channels[2].mean};
}

Eigen::Vector3d PositionSummary::gyro_mean() const {
  return {channels[3].mean, channels[4].mean, channels[5].mean};
}

Status SummaryOptions::Check() const {
  return CheckBounds("outlier_threshold", outlier_threshold, kOutlierThresholdBounds);
}

Result<PositionSummary> SummarizePosition(const Recording& rec, const SummaryOptions& options) {
  if (Status s = options.Check(); !s.ok()) return s;
  PositionSummary summary;
  summary.file = rec.source;
  summary.device_id = rec.device_id;
  summary.product_code = rec.product_code;
  summary.rows = rec.size();
  std::optional<double> rate_hz = rec.update_rate_hz;
  if (rec.time_s.size() > 1 && rec.time_s.back() > rec.time_s.front()) {
    const double span = rec.time_s.back() - rec.time_s.front();
    summary.start_s = rec.time_s.front();
    rate_hz = (rec.size() - 1) / span;
  }
  if (rate_hz && *rate_hz > 0) summary.duration_s = rec.size() / *rate_hz;
  std::array<std::vector<std::uint8_t>, kChannelCount> kept;
  std::vector<ChannelPass> passes;
  passes.reserve(kChannelCount);
  for (int c = 0; c < kChannelCount; ++c) {
    const std::vector<double>& x = rec.channels[c];
    ChannelSummary& s = summary.channels[c];
    double shift = 0;
    s.outliers_removed = ZScoreFilter(x, options.outlier_threshold, &kept[c], &shift);
    s.missing = rec.missing[c];
    const ChannelPass& pass = passes.emplace_back(x, kept[c], shift);
    const std::size_t n = pass.count();
    if (n < std::max<std::size_t>(options.min_samples, 2)) {
      return Status::InvalidInput(
          rec.source + ": column " + kChannelNames[c] + " has " + std::to_string(n) +
          " usable samples (" + std::to_string(s.missing) + " missing, " +
          std::to_string(s.outliers_removed) + " outliers) of " + std::to_string(rec.size()) +
          "; at least " + std::to_string(options.min_samples) +
          " are needed for a mean and its standard error");
    }
    s.mean = pass.mean();
    const double d = s.mean - shift;
    s.std = std::sqrt(std::max(0.0, ChannelPass::Sum(pass.s2) - n * d * d) / (n - 1));
    s.samples = n;
    s.std_error = StdError(pass, *s.std);
    if (summary.duration_s) {
      s.bias_walk = EstimateWalk(pass, rec.size(), *summary.duration_s);
    }
  }

  // Static-pose checks, window by window.
  const Eigen::Vector3d f_mean = summary.accel_mean();
  const std::size_t rows = rec.size();
  for (std::size_t w = 0; w < kMotionWindows; ++w) {
    const std::size_t first = w * kBatches / kMotionWindows;
    const std::size_t last = (w + 1) * kBatches / kMotionWindows;
    const std::size_t begin = rows * first / kBatches, end = rows * last / kBatches;
    if (begin == end) continue;
    Eigen::Vector3d f, omega;
    for (int a = 0; a < 3; ++a) {
      f[a] = passes[a].BatchMean(first, last);
      omega[a] = passes[3 + a].BatchMean(first, last);
    }
    if (f.allFinite()) {
      const double angle = AngleDeg(f, f_mean);
      if (angle > options.max_motion_deg) {
        return Status::InvalidInput(
            rec.source + ": the IMU moved: in " + Span(rec, begin, end) +
            Format(" the specific force points %.2f deg away from the recording's mean "
                   "direction (limit %.2f deg); a six-position file must hold one static pose",
                   angle, options.max_motion_deg));
      }
    }
    if (omega.allFinite() && omega.norm() > options.max_rate_rad_s) {
      return Status::InvalidInput(
          rec.source + ": in " + Span(rec, begin, end) +
          Format(" the gyroscope reads %.3g rad/s on average (limit %.3g rad/s): the IMU was "
                 "turning, or the gyroscope was recorded in deg/s (set gyro_unit=deg/s)",
                 omega.norm(), options.max_rate_rad_s));
    }
  }
  double norm_sum = 0, norm_ss = 0;
  std::size_t norm_n = 0;
  for (std::size_t i = 0; i < rows; ++i) {
    if (!(kept[0][i] && kept[1][i] && kept[2][i])) continue;
    const double norm = Eigen::Vector3d(rec.channels[0][i], rec.channels[1][i],
                                        rec.channels[2][i]).norm();
    norm_sum += norm;
    norm_ss += norm * norm;
    ++norm_n;
  }
  if (norm_n > 1) {
    const double m = norm_sum / norm_n;
    const double norm_std = std::sqrt(std::max(0.0, (norm_ss - norm_n * m * m) / (norm_n - 1)));
    if (norm_std > options.max_accel_norm_std_m_s2) {
      return Status::InvalidInput(
          rec.source + Format(": |specific force| varies by %.3g m/s2 (1 sigma, limit %.3g "
                              "m/s2): the IMU was shaken or vibrating",
                              norm_std, options.max_accel_norm_std_m_s2));
    }
  }
  summary.temperature_c = rec.mean_temperature_c();
  if (Status s = CheckSummary(summary, options); !s.ok()) return s;
  return summary;
}

Status CheckSummary(const PositionSummary& p, const SummaryOptions& options) {
  for (int c = 0; c < kChannelCount; ++c) {
    const ChannelSummary& ch = p.channels[c];
    const std::string where = p.file + ": " + kChannelNames[c];
    const double std_limit = c < 3 ? options.max_accel_norm_std_m_s2 : options.max_rate_rad_s;
    if (!std::isfinite(ch.mean)) return Status::InvalidInput(where + ": the mean is not finite");
    if (ch.std && !(*ch.std >= 0 && *ch.std <= std_limit)) {
      return Status::InvalidInput(
          where + Format(": a standard deviation of %.3g is not one of a still IMU (0 to %.3g)",
                         *ch.std, std_limit));
    }
    if (ch.samples && *ch.samples < std::max<std::size_t>(options.min_samples, 2)) {
      return Status::InvalidInput(where + ": " + std::to_string(*ch.samples) +
                                  " samples; at least " + std::to_string(options.min_samples) +
                                  " are needed");
    }
  }
  if (p.temperature_c && !(*p.temperature_c >= options.min_temperature_c &&
                           *p.temperature_c <= options.max_temperature_c)) {
    return Status::InvalidInput(
        p.file + Format(": a mean temperature of %.3g °C is not one of an IMU at work (%.0f to "
                        "%.0f °C): the column is likely in another unit or not a temperature",
                        *p.temperature_c, options.min_temperature_c, options.max_temperature_c));
  }
  const double rate = p.gyro_mean().stableNorm();  // no overflow of 1e300 to inf
  if (!(rate <= options.max_rate_rad_s)) {
    return Status::InvalidInput(
        p.file + Format(": the gyroscope reads %.3g rad/s on average (limit %.3g rad/s): the IMU "
                        "was turning, or the gyroscope was recorded in deg/s (set "
                        "gyro_unit=deg/s)",
                        rate, options.max_rate_rad_s));
  }
  return Status::Ok();
}

Result<std::vector<PositionSummary>> SummarizeRecordings(std::size_t count, const RecordingRead& read,
                                                         const SummaryOptions& options) {
  std::vector<std::optional<Result<PositionSummary>>> results(count);
  ParallelFor(count, [&](std::size_t i) {
    // The sample times place the pose in the test (PositionSummary::start_s).
    Result<Recording> recording = read(i, {.time = ReadColumns::Time::kRead});
    if (!recording.ok()) {
      results[i] = recording.status();
      return;
    }
    results[i] = SummarizePosition(*recording, options);
  });
  std::vector<PositionSummary> summaries;
  for (auto& r : results) {
    if (!r->ok()) return r->status();
    summaries.push_back(std::move(r->value()));
  }
  return summaries;
}

Result<std::vector<PositionSummary>> SummarizeRecordings(const std::vector<RecordingText>& inputs,
                                                         const InputUnits& units,
                                                         const SummaryOptions& options) {
  Result<std::vector<PositionSummary>> summaries = SummarizeRecordings(
      inputs.size(),
      [&](std::size_t i, ReadColumns columns) {
        return inputs[i].ReadWith([&](std::size_t size) {
          return XsensTextReader(inputs[i].name, units, columns, size);
        });
      },
      options);
  if (!summaries.ok()) return summaries;
  for (std::size_t i = 0; i < inputs.size(); ++i) (*summaries)[i].label = inputs[i].label;
  return summaries;
}

}  // namespace imucal
