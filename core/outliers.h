// The seed report's Z-score outlier filter.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace imucal {

// The filter's three passes over one channel's samples, for a channel held whole
// (ZScoreFilter) or read in pieces, too long to hold: each pass sees every
// sample in the same order, and the passes give the same μ, σ and verdicts.
class ZScorePasses {
 public:
  explicit ZScorePasses(double threshold) : threshold_(threshold) {}

  // Pass 1: μ over the finite samples.
  void AddToMean(double v) {
    if (std::isnan(v)) return;
    sum_ += v;
    ++count_;
  }
  std::size_t count() const { return count_; }  // finite samples
  double mean() const { return sum_ / count_; }

  // Pass 2, once pass 1 is done: the population σ; EndSpread once it is done.
  void AddToSpread(double v) {
    if (std::isnan(v)) return;
    const double d = v - mean();
    squares_ += d * d;
  }
  void EndSpread() {
    const double sigma = std::sqrt(squares_ / count_);
    filter_ = threshold_ > 0 && sigma > 0;
    limit_ = threshold_ * sigma;
    mean_ = mean();
  }

  // Pass 3, after EndSpread: whether v is kept. NaN never is.
  bool Kept(double v) const { return !std::isnan(v) && !(filter_ && std::abs(v - mean_) > limit_); }

 private:
  const double threshold_;
  double sum_ = 0, squares_ = 0;
  std::size_t count_ = 0;
  bool filter_ = false;
  double limit_ = 0, mean_ = 0;
};

// Marks in *kept (resized to x.size()) the samples of one channel to keep: a
// sample is dropped when |x − μ| / σ > threshold, with μ and the population σ taken
// once over the channel's finite samples (the seed's one-pass filter). NaN samples
// are never kept. threshold <= 0 keeps every finite sample; σ = 0 drops nothing.
// Returns how many finite samples were dropped; *mean (when given) receives μ.
std::size_t ZScoreFilter(const std::vector<double>& x, double threshold,
                         std::vector<std::uint8_t>* kept, double* mean = nullptr);

}  // namespace imucal
