// Z-score filter, as in the seed's detect_and_remove_outliers (numpy mean, std ddof=0).
#include "core/outliers.h"

#include <cmath>

namespace imucal {

std::size_t ZScoreFilter(const std::vector<double>& x, double threshold,
                         std::vector<std::uint8_t>* kept, double* mean_out) {
  kept->assign(x.size(), 0);
  ZScorePasses z(threshold);
  for (double v : x) z.AddToMean(v);
  if (z.count() == 0) return 0;
  if (mean_out != nullptr) *mean_out = z.mean();
  for (double v : x) z.AddToSpread(v);
  z.EndSpread();
  std::size_t dropped = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i])) continue;
    if (z.Kept(x[i])) {
      (*kept)[i] = 1;
    } else {
      ++dropped;
    }
  }
  return dropped;
}

}  // namespace imucal
