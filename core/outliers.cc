// Z-score filter, as in the seed's detect_and_remove_outliers (numpy mean, std ddof=0).
#include "core/outliers.h"

#include <cmath>

namespace imucal {

std::size_t ZScoreFilter(const std::vector<double>& x, double threshold,
                         std::vector<std::uint8_t>* kept, double* mean_out) {
  kept->assign(x.size(), 0);
  double sum = 0;
  std::size_t n = 0;
  for (double v : x) {
    if (!std::isnan(v)) {
      sum += v;
      ++n;
    }
  }
  if (n == 0) return 0;
  const double mean = sum / n;
  if (mean_out != nullptr) *mean_out = mean;
  double ss = 0;
  for (double v : x) {
    if (!std::isnan(v)) ss += (v - mean) * (v - mean);
  }
  const double sigma = std::sqrt(ss / n);
  const double limit = threshold * sigma;
  const bool filter = threshold > 0 && sigma > 0;
  std::size_t dropped = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i])) continue;
    if (filter && std::abs(x[i] - mean) > limit) {
      ++dropped;
    } else {
      (*kept)[i] = 1;
    }
  }
  return dropped;
}

}  // namespace imucal
