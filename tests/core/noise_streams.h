// Simulated rate samples with known noise terms, for tests of the Allan analysis
// and of what is derived from it.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace imucal::testing {

// Rate samples with white noise of density n (unit·√s) and a random walk of k
// (unit/√s): σ²(τ) = n²/τ + k²τ/3.
inline std::vector<double> WhiteAndWalk(double n, double k, double tau0_s, std::size_t samples,
                                        std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> unit;
  std::vector<double> y(samples);
  double walk = 0;
  for (double& v : y) {
    walk += k * std::sqrt(tau0_s) * unit(rng);
    v = 0.02 + walk + n / std::sqrt(tau0_s) * unit(rng);
  }
  return y;
}

}  // namespace imucal::testing
