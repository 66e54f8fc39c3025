// Allan deviation, its confidence intervals, and the noise terms read from it.
#include "core/allan.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Dense>

#include "core/chi_square.h"
#include "core/messages.h"
#include "core/parallel.h"

namespace imucal {
namespace {

// The 68.27 % (±1σ) interval of a χ² variance estimate.
constexpr double kLowerTail = 0.158655253931457;
constexpr double kUpperTail = 1 - kLowerTail;
// IEEE Std 952-1997 C.1: the flicker floor of the Allan deviation is
// √(2 ln 2 / π) ≈ 0.664 times the bias instability.
constexpr double kFlickerFloor = 0.664;
// A term is read only where its part of the fitted model is at least this much.
constexpr double kDominance = 0.9;
// Points with fewer degrees of freedom are too uncertain to read a term from.
constexpr double kMinReadableEdf = 4;

// σ²(τ) = a/τ + b + c·τ, the white, flicker and random-walk FM parts.
struct NoiseModel {
  Eigen::Vector3d coefficients = Eigen::Vector3d::Zero();  // a, b, c
  // Of the coefficients fitted (zero for those left out), as if the points'
  // variances were independent: (AᵀWA)⁻¹.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Parts(double tau_s) const {
    return {coefficients[0] / tau_s, coefficients[1], coefficients[2] * tau_s};
  }
};

// Weighted least squares with a, b, c >= 0: the best of the fits on each subset of
// the three terms whose coefficients all come out non-negative.
NoiseModel FitNoiseModel(const std::vector<AllanPoint>& points,
                         const std::vector<double>& weights) {
  const int n = static_cast<int>(points.size());
  Eigen::MatrixXd design(n, 3);
  Eigen::VectorXd variance(n);
  for (int i = 0; i < n; ++i) {
    const double w = std::sqrt(weights[i]);
    design.row(i) << w / points[i].tau_s, w, w * points[i].tau_s;
    variance[i] = w * points[i].deviation * points[i].deviation;
  }
  NoiseModel best;
  double best_residual = variance.squaredNorm();  // the empty model
  for (int subset = 1; subset < 8; ++subset) {
    std::vector<int> terms;
    for (int t = 0; t < 3; ++t) {
      if (subset & (1 << t)) terms.push_back(t);
    }
    Eigen::MatrixXd a(n, static_cast<int>(terms.size()));
    for (std::size_t j = 0; j < terms.size(); ++j) a.col(static_cast<int>(j)) = design.col(terms[j]);
    const Eigen::VectorXd x = a.colPivHouseholderQr().solve(variance);
    if ((x.array() < 0).any() || !x.allFinite()) continue;
    const double residual = (a * x - variance).squaredNorm();
    if (residual < best_residual) {
      best_residual = residual;
      best.coefficients.setZero();
      best.covariance.setZero();
      const Eigen::MatrixXd inverse = (a.transpose() * a).inverse();
      for (std::size_t j = 0; j < terms.size(); ++j) {
        best.coefficients[terms[j]] = x[static_cast<int>(j)];
        for (std::size_t l = 0; l < terms.size(); ++l) {
          best.covariance(terms[j], terms[l]) = inverse(static_cast<int>(j), static_cast<int>(l));
        }
      }
    }
  }
  return best;
}

PowerLawNoise Dominant(const Eigen::Vector3d& parts) {
  if (parts.sum() <= 0) return PowerLawNoise::kWhiteFm;
  Eigen::Index largest;
  parts.maxCoeff(&largest);
  constexpr PowerLawNoise kByTerm[] = {PowerLawNoise::kWhiteFm, PowerLawNoise::kFlickerFm,
                                       PowerLawNoise::kRandomWalkFm};
  return kByTerm[largest];
}

// Sets each point's edf for its noise type.
void SetEdf(std::vector<AllanPoint>* points, std::int64_t phase_points) {
  for (AllanPoint& p : *points) {
    // The approximations are for the usual ranges; the edf never exceeds the
    // number of second differences, nor falls below one.
    p.edf = std::clamp(OverlappingAllanEdf(p.noise, phase_points, p.cluster), 1.0,
                       static_cast<double>(phase_points - 2 * p.cluster));
  }
}

// Sets each point's interval from its edf.
void SetIntervals(std::vector<AllanPoint>* points) {
  for (AllanPoint& p : *points) {
    p.low = p.deviation * std::sqrt(p.edf / ChiSquareQuantile(kUpperTail, p.edf));
    p.high = p.deviation * std::sqrt(p.edf / ChiSquareQuantile(kLowerTail, p.edf));
  }
}

NoiseTerm ReadTerm(const AllanPoint& p, double scale) {
  NoiseTerm term;
  term.resolved = true;
  term.value = p.deviation * scale;
  term.low = p.low * scale;
  term.high = p.high * scale;
  term.tau_s = p.tau_s;
  return term;
}

// K from the fitted model's random-walk part, σ² = c·τ with c = K²/3, and its
// interval from c ± its standard error. The fit counts every point as independent,
// but overlapping estimates a few cluster sizes apart share most of their
// differences, so its covariance is scaled by kCorrelation, a factor set by
// simulation, not derived: with it the errors over their standard uncertainty have
// an RMS of 0.9 to 1.0 on three-hour recordings of four noise mixes (AllanTest holds
// 0.7 to 1.4 on 40). `at`: the point the part dominates with the most degrees of
// freedom. nullopt when the fit's covariance gives no usable error (singular).
std::optional<NoiseTerm> FittedWalk(const NoiseModel& model, const AllanPoint& at) {
  constexpr double kCorrelation = 10;
  const auto k = [](double c) { return std::sqrt(3 * std::max(0.0, c)); };
  const double c = model.coefficients[2];
  const double variance = model.covariance(2, 2) * kCorrelation;
  if (!(std::isfinite(variance) && variance > 0)) return std::nullopt;
  const double se = std::sqrt(variance);
  NoiseTerm term;
  term.resolved = true;
  term.value = k(c);
  term.low = k(c - se);
  term.high = k(c + se);
  term.tau_s = at.tau_s;
  return term;
}

NoiseTerm Unresolved(std::string reason) {
  NoiseTerm term;
  term.reason = std::move(reason);
  return term;
}

}  // namespace

std::vector<std::int64_t> AllanClusterSizes(std::int64_t phase_points, int per_decade) {
  std::vector<std::int64_t> sizes;
  const std::int64_t largest = (phase_points - 1) / 2;
  for (std::int64_t m = 1; m <= largest; m *= 2) sizes.push_back(m);
  for (int j = 0;; ++j) {
    const auto m = static_cast<std::int64_t>(std::llround(std::pow(10.0, double(j) / per_decade)));
    if (m > largest) break;
    sizes.push_back(m);
  }
  std::sort(sizes.begin(), sizes.end());
  sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());
  return sizes;
}

std::vector<double> PhaseFromRate(std::vector<double> rate, double tau0_s) {
  long double sum = 0;
  for (double y : rate) sum += y;
  const long double mean = rate.empty() ? 0 : sum / rate.size();
  const std::size_t n = rate.size();
  rate.push_back(0);
  long double x = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double y = rate[k];
    rate[k] = static_cast<double>(x);
    x += (y - mean) * tau0_s;
  }
  rate[n] = static_cast<double>(x);
  return rate;
}

double AllanDeviation(std::span<const double> phase, double tau0_s, std::int64_t m) {
  const auto n = static_cast<std::int64_t>(phase.size());
  double sum = 0;
  std::int64_t terms = 0;
  for (std::int64_t i = 0; i + 2 * m < n; i += m, ++terms) {
    const double d = phase[i + 2 * m] - 2 * phase[i + m] + phase[i];
    sum += d * d;
  }
  const double tau = m * tau0_s;
  return std::sqrt(sum / (2.0 * terms * tau * tau));
}

namespace {

// Σ (x[i+2m] − 2x[i+m] + x[i])² over every i: the whole cost of a long
// recording's curve. Four partial sums, which the compiler keeps in vector
// registers.
[[gnu::always_inline]] inline double SumOfSquaredSecondDifferences(const double* x,
                                                                    std::int64_t n,
                                                                    std::int64_t m) {
  double partial[4] = {0, 0, 0, 0};
  std::int64_t i = 0;
  for (; i + 3 + 2 * m < n; i += 4) {
    for (int j = 0; j < 4; ++j) {
      const double d = x[i + j + 2 * m] - 2 * x[i + j + m] + x[i + j];
      partial[j] += d * d;
    }
  }
  double sum = (partial[0] + partial[1]) + (partial[2] + partial[3]);
  for (; i + 2 * m < n; ++i) {
    const double d = x[i + 2 * m] - 2 * x[i + m] + x[i];
    sum += d * d;
  }
  return sum;
}

#if defined(__x86_64__)
// The same sum in 256-bit registers, where the processor has AVX2 (the same
// operations in the same order: the same result). Chosen at run time, not by an
// ifunc: sanitizer runtimes cannot run a resolver before they start. Elsewhere
// (arm64: NEON is in every such processor) the portable loop is what the
// compiler vectorises.
[[gnu::target("avx2")]] double SumOfSquaredSecondDifferencesAvx2(const double* x,
                                                                  std::int64_t n,
                                                                  std::int64_t m) {
  return SumOfSquaredSecondDifferences(x, n, m);
}
#endif

double SumOfSquaredSecondDifferencesHere(const double* x, std::int64_t n, std::int64_t m) {
#if defined(__x86_64__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return SumOfSquaredSecondDifferencesAvx2(x, n, m);
#endif
  return SumOfSquaredSecondDifferences(x, n, m);
}

}  // namespace

double OverlappingAllanDeviation(std::span<const double> phase, double tau0_s,
                                 std::int64_t m) {
  const auto n = static_cast<std::int64_t>(phase.size());
  const double sum = SumOfSquaredSecondDifferencesHere(phase.data(), n, m);
  const double tau = m * tau0_s;
  return std::sqrt(sum / (2.0 * static_cast<double>(n - 2 * m) * tau * tau));
}

const char* Name(PowerLawNoise noise) {
  switch (noise) {
    case PowerLawNoise::kWhitePm: return "white_pm";
    case PowerLawNoise::kFlickerPm: return "flicker_pm";
    case PowerLawNoise::kWhiteFm: return "white_fm";
    case PowerLawNoise::kFlickerFm: return "flicker_fm";
    case PowerLawNoise::kRandomWalkFm: return "random_walk_fm";
  }
  return "unknown";
}

double OverlappingAllanEdf(PowerLawNoise noise, std::int64_t phase_points, std::int64_t m) {
  const double n = static_cast<double>(phase_points);
  const double md = static_cast<double>(m);
  switch (noise) {
    case PowerLawNoise::kWhitePm:
      return (n + 1) * (n - 2 * md) / (2 * (n - md));
    case PowerLawNoise::kFlickerPm:
      return std::exp(std::sqrt(std::log((n - 1) / (2 * md)) *
                                std::log((2 * md + 1) * (n - 1) / 4)));
    case PowerLawNoise::kWhiteFm:
      return (3 * (n - 1) / (2 * md) - 2 * (n - 2) / n) * 4 * md * md / (4 * md * md + 5);
    case PowerLawNoise::kFlickerFm:
      return m == 1 ? 2 * (n - 2) * (n - 2) / (2.3 * n - 4.9)
                    : 5 * n * n / (4 * md * (n + 3 * md));
    case PowerLawNoise::kRandomWalkFm:
      return (n - 2) / md * ((n - 1) * (n - 1) - 3 * md * (n - 1) + 4 * md * md) /
             ((n - 3) * (n - 3));
  }
  return 1;
}

Result<AllanAnalysis> AnalyzeAllan(std::vector<double> rate, double tau0_s,
                                   const std::string& what) {
  if (!(tau0_s > 0) || !std::isfinite(tau0_s)) {
    return Status::InvalidInput(what + ": the sample interval must be a positive number of "
                                "seconds, not " + text::Format("%g", tau0_s));
  }
  constexpr std::size_t kMinSamples = 16;
  if (rate.size() < kMinSamples) {
    return Status::InvalidInput(what + ": " + std::to_string(rate.size()) +
                                " samples are too few for an Allan deviation (at least " +
                                std::to_string(kMinSamples) + ")");
  }
  for (std::size_t k = 0; k < rate.size(); ++k) {
    if (!std::isfinite(rate[k])) {
      return Status::InvalidInput(what + ": sample " + std::to_string(k + 1) +
                                  " is missing: the Allan deviation needs an unbroken series");
    }
  }
  AllanAnalysis out;
  out.tau0_s = tau0_s;
  out.samples = static_cast<std::int64_t>(rate.size());
  const std::vector<double> phase = PhaseFromRate(std::move(rate), tau0_s);
  const auto phase_points = static_cast<std::int64_t>(phase.size());
  for (std::int64_t m : AllanClusterSizes(phase_points)) {
    AllanPoint p;
    p.cluster = m;
    p.tau_s = m * tau0_s;
    p.deviation = OverlappingAllanDeviation(phase, tau0_s, m);
    out.points.push_back(p);
  }
  if (std::all_of(out.points.begin(), out.points.end(),
                  [](const AllanPoint& p) { return p.deviation == 0; })) {
    return Status::InvalidInput(what + ": every sample has the same value: no noise to "
                                "characterize (a channel that is not connected?)");
  }
  // The noise types set the edf, and the edf the fit's weights (the variance of a
  // χ² variance estimate is 2σ⁴/edf): a few rounds settle both.
  NoiseModel model;
  SetEdf(&out.points, phase_points);
  for (int round = 0; round < 3; ++round) {
    std::vector<double> weights;
    for (const AllanPoint& p : out.points) {
      const double v = round == 0 ? p.deviation * p.deviation : model.Parts(p.tau_s).sum();
      weights.push_back(v > 0 ? p.edf / (2 * v * v) : 0);
    }
    model = FitNoiseModel(out.points, weights);
    for (AllanPoint& p : out.points) p.noise = Dominant(model.Parts(p.tau_s));
    SetEdf(&out.points, phase_points);
  }
  SetIntervals(&out.points);
  const auto dominated_by = [&](const AllanPoint& p, int term) {
    const Eigen::Vector3d parts = model.Parts(p.tau_s);
    return parts.sum() > 0 && parts[term] >= kDominance * parts.sum();
  };

  const AllanPoint* white = nullptr;
  const AllanPoint* walk = nullptr;
  for (const AllanPoint& p : out.points) {
    if (dominated_by(p, 0) &&
        (!white || std::abs(std::log(p.tau_s)) < std::abs(std::log(white->tau_s)))) {
      white = &p;
    }
    if (p.edf >= kMinReadableEdf && dominated_by(p, 2) && (!walk || p.edf > walk->edf)) {
      walk = &p;
    }
  }
  const double longest_s = out.points.back().tau_s;
  out.random_walk =
      white ? ReadTerm(*white, std::sqrt(white->tau_s))
            : Unresolved("no part of the curve follows the -1/2 slope of white noise; the "
                         "shortest cluster time is " + text::Format("%g s", tau0_s));
  const std::optional<NoiseTerm> fitted = walk ? FittedWalk(model, *walk) : std::nullopt;
  out.rate_random_walk =
      fitted ? *fitted
      : walk ? Unresolved("the noise model's fit gives no standard error for its random-walk part "
                          "(its points are too few or too alike)")
             : Unresolved(text::Format(
                   "the recording (%.0f s) is too short for the +1/2 slope of rate random walk "
                   "to show: the curve reaches %g s without it; record several times longer",
                   out.samples * tau0_s, longest_s));
  // B is the lowest point where the curve has stopped falling as white noise does.
  // The last points rest on one or two independent differences: shown, not read.
  const auto readable_end =
      std::find_if(out.points.begin(), out.points.end(),
                   [](const AllanPoint& p) { return p.edf < kMinReadableEdf; });
  const auto lowest = std::min_element(
      out.points.begin(), readable_end,
      [](const AllanPoint& a, const AllanPoint& b) { return a.deviation < b.deviation; });
  if (lowest == readable_end || lowest + 1 == readable_end || dominated_by(*lowest, 0)) {
    out.bias_instability = Unresolved(text::Format(
        "the curve still falls at the longest cluster time it can resolve (%g s): no flat "
        "part yet; record longer",
        lowest == readable_end ? tau0_s : lowest->tau_s));
  } else if (lowest == out.points.begin()) {
    out.bias_instability = Unresolved(
        "the curve rises from the shortest cluster time: no flat part below it");
  } else {
    out.bias_instability = ReadTerm(*lowest, 1 / kFlickerFloor);
  }
  return out;
}

Result<RecordingAllan> AnalyzeRecordingAllan(Recording recording, double tau0_s) {
  RecordingAllan out;
  out.tau0_s = tau0_s;
  out.device_id = recording.device_id;
  std::array<std::optional<Status>, kChannelCount> errors;
  ParallelFor(kChannelCount, [&](std::size_t c) {
    std::vector<double>& samples = recording.channels[c];
    if (std::none_of(samples.begin(), samples.end(),
                     [](double v) { return std::isfinite(v); })) {
      return;
    }
    Result<AllanAnalysis> a =
        AnalyzeAllan(std::move(samples), tau0_s, recording.source + ": " + kChannelNames[c]);
    if (a.ok()) {
      out.channels[c] = std::move(a.value());
    } else {
      errors[c] = a.status();
    }
  });
  for (const std::optional<Status>& e : errors) {
    if (e) return *e;
  }
  if (std::none_of(out.channels.begin(), out.channels.end(),
                   [](const auto& c) { return c.has_value(); })) {
    return Status::InvalidInput(recording.source + ": no channel has samples");
  }
  return out;
}

Result<double> SampleInterval(const Recording& recording) {
  if (recording.update_rate_hz && *recording.update_rate_hz > 0) {
    return 1 / *recording.update_rate_hz;
  }
  const std::vector<double>& t = recording.time_s;
  if (t.size() < 2) {
    return Status::InvalidInput(recording.source + ": the header gives no update rate and " +
                                recording.no_times() + ": give the sample rate");
  }
  std::vector<double> steps(t.size() - 1);
  for (std::size_t k = 0; k + 1 < t.size(); ++k) steps[k] = t[k + 1] - t[k];
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  const double median = steps[steps.size() / 2];
  if (!(median > 0)) {
    return Status::InvalidInput(recording.source + ": the time column does not increase: "
                                "give the sample rate");
  }
  return median;
}

}  // namespace imucal
