// The seed report's Z-score outlier filter.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace imucal {

// Marks in *kept (resized to x.size()) the samples of one channel to keep: a
// sample is dropped when |x − μ| / σ > threshold, with μ and the population σ taken
// once over the channel's finite samples (the seed's one-pass filter). NaN samples
// are never kept. threshold <= 0 keeps every finite sample; σ = 0 drops nothing.
// Returns how many finite samples were dropped; *mean (when given) receives μ.
std::size_t ZScoreFilter(const std::vector<double>& x, double threshold,
                         std::vector<std::uint8_t>* kept, double* mean = nullptr);

}  // namespace imucal
