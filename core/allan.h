// Allan deviation (overlapping and non-overlapping) of a static recording, with
// confidence intervals, and the IEEE Std 952 noise terms read from the curve.
//
// Sources: W. J. Riley, "Handbook of Frequency Stability Analysis", NIST SP 1065
// (2008): the Allan and overlapping Allan variances of phase data, and the simple
// approximations to the equivalent degrees of freedom (edf) of the overlapping
// Allan variance for each power-law noise; IEEE Std 952-1997 Annex C for the
// noise terms: σ(τ) = N/√τ (angle or velocity random walk), the flat minimum
// 0.664·B (bias instability), σ(τ) = K·√(τ/3) (rate or acceleration random walk).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/option_bounds.h"
#include "core/recording.h"
#include "core/status.h"

namespace imucal {

// Cluster sizes m (τ = m·τ0) for a series of `phase_points` phase samples: every
// octave 2^k and `per_decade` log-spaced sizes per decade, ascending, each with at
// least one overlapping term (m <= (phase_points - 1) / 2). Empty below 3 points.
std::vector<std::int64_t> AllanClusterSizes(std::int64_t phase_points, int per_decade = 10);

// Phase of rate samples y, tau0_s apart: x_0 = 0, x_{k+1} = x_k + (y_k − ȳ)·τ0.
// The mean, which cancels in every second difference, is removed to keep the
// sums small (and so exact to more digits). The phase takes the samples' place:
// a series moved in costs no second copy.
std::vector<double> PhaseFromRate(std::vector<double> rate, double tau0_s);

// Allan deviation of phase data at cluster size m, 1 <= m <= (size − 1) / 2:
// non-overlapping (second differences m apart) or overlapping (every one).
double AllanDeviation(std::span<const double> phase, double tau0_s, std::int64_t m);
double OverlappingAllanDeviation(std::span<const double> phase, double tau0_s,
                                 std::int64_t m);

// The power-law noise that dominates a point of the curve, named for frequency
// data as SP 1065 does: for a gyroscope, white FM is angle random walk, flicker FM
// bias instability, random-walk FM rate random walk; white PM is quantization.
enum class PowerLawNoise { kWhitePm, kFlickerPm, kWhiteFm, kFlickerFm, kRandomWalkFm };
const char* Name(PowerLawNoise noise);  // "white_pm", …, "random_walk_fm"

// Equivalent degrees of freedom of the overlapping Allan variance at cluster size
// m of `phase_points` points (SP 1065's simple approximations).
double OverlappingAllanEdf(PowerLawNoise noise, std::int64_t phase_points, std::int64_t m);

struct AllanPoint {
  double tau_s = 0;
  std::int64_t cluster = 0;  // m, samples per cluster
  double deviation = 0;      // overlapping Allan deviation, the unit of the data
  double edf = 0;            // equivalent degrees of freedom
  double low = 0, high = 0;  // 68.27 % confidence interval of the deviation (χ²)
  PowerLawNoise noise = PowerLawNoise::kWhiteFm;  // dominant, from the fitted model
};

// One noise term, in the SI unit of the data: N in unit·√s (= unit/√Hz), B in unit,
// K in unit/√s. Not resolved when the curve has no part the term dominates.
struct NoiseTerm {
  bool resolved = false;
  double value = 0;
  double low = 0, high = 0;  // 68.27 % interval (N, B: that of the point read)
  double tau_s = 0;          // the point of the curve it was read from (K: dominated)
  std::string reason;        // why it is not resolved
};

struct AllanAnalysis {
  double tau0_s = 0;
  std::int64_t samples = 0;
  std::vector<AllanPoint> points;
  NoiseTerm random_walk;      // N: angle (gyro) or velocity (accelerometer) random walk
  NoiseTerm bias_instability;  // B
  NoiseTerm rate_random_walk;  // K: rate (gyro) or acceleration (accelerometer) random walk
};

// The overlapping Allan deviation of one channel of rate samples, tau0_s apart, at
// AllanClusterSizes, with 68 % intervals, and its noise terms. Which noise dominates
// each point comes from a weighted least-squares fit of σ²(τ) = a/τ + b + c·τ
// (a, b, c >= 0) to the curve; a term is read only from points where its part of
// that model is at least 90 % of the whole:
//  - N from the point nearest τ = 1 s, on the line of slope −½ through it;
//  - B from the lowest point with at least 4 degrees of freedom, when white noise
//    no longer dominates there and the curve rises or levels off after it;
//  - K from the model's random-walk part, c = K²/3, when some point with at least
//    4 degrees of freedom is dominated by it; its interval from c's standard
//    error, scaled for the points' correlation (FittedWalk in allan.cc).
// Errors: fewer than 16 samples, a missing (NaN) sample, tau0_s <= 0.
Result<AllanAnalysis> AnalyzeAllan(std::vector<double> rate, double tau0_s,
                                   const std::string& what);

// Every channel of a recording that has samples (a channel all NaN is left out: the
// file had no such column), one channel per core. Its channels become the phase:
// a recording moved in is analysed in its own memory.
struct RecordingAllan {
  double tau0_s = 0;
  std::string device_id;  // the recording's, empty when its file names none
  std::array<std::optional<AllanAnalysis>, kChannelCount> channels;
};
Result<RecordingAllan> AnalyzeRecordingAllan(Recording recording, double tau0_s);

// The sample interval of a recording: 1 / the header's update rate, else the median
// step of its time column. Errors when it has neither, or its time column does not
// increase.
Result<double> SampleInterval(const Recording& recording);

// The sample rates a recording's rate may be given at (rate_hz), when its header
// has none.
inline constexpr Bounds kSampleRateBounds{0.001, 100000};

}  // namespace imucal
