// WGS-84 normal gravity (NIMA TR8350.2, 3rd ed., chapter 4).
#include "core/earth.h"

#include <cassert>
#include <cmath>

#include "core/units.h"

namespace imucal {

double NormalGravity(double latitude_deg, double height_m) {
  assert(std::abs(latitude_deg) <= 90.0);
  constexpr double kGammaEquator = 9.7803253359;    // m/s²
  constexpr double kSomiglianaK = 0.00193185265241;
  constexpr double kE2 = 0.00669437999013;          // first eccentricity squared
  constexpr double kA = 6378137.0;                  // semi-major axis, m
  constexpr double kF = 1.0 / 298.257223563;        // flattening
  constexpr double kM = 0.00344978650684;           // ω²a²b/GM
  const double s2 = std::pow(std::sin(latitude_deg * kRadPerDeg), 2);
  const double gamma = kGammaEquator * (1 + kSomiglianaK * s2) / std::sqrt(1 - kE2 * s2);
  return gamma * (1 - 2 * height_m / kA * (1 + kF + kM - 2 * kF * s2) +
                  3 * height_m * height_m / (kA * kA));
}

}  // namespace imucal
