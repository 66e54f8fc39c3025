// WGS-84 normal gravity against the values published in NIMA TR8350.2.
#include "core/earth.h"

#include <cmath>

#include <gtest/gtest.h>

namespace imucal {
namespace {

TEST(EarthTest, NormalGravityMatchesPublishedEquatorAndPoleValues) {
  // TR8350.2 table 3.4: normal gravity at the equator and at the poles.
  EXPECT_NEAR(NormalGravity(0, 0), 9.7803253359, 1e-10);
  EXPECT_NEAR(NormalGravity(90, 0), 9.8321849378, 1e-9);
  EXPECT_NEAR(NormalGravity(-90, 0), 9.8321849378, 1e-9);
}

TEST(EarthTest, NormalGravityAgreesWithSomiglianaTwoAxisForm) {
  // Somigliana's formula written with both semi-axes and both normal gravities
  // (TR8350.2 eq. 4-1, first form): γ = (a γe cos²φ + b γp sin²φ) / √(a² cos²φ + b² sin²φ).
  const double a = 6378137.0, b = 6356752.3142, ge = 9.7803253359, gp = 9.8321849378;
  for (double lat : {-60.0, 0.0, 30.0, 45.0, 52.239, 75.0}) {
    const double phi = lat * 3.14159265358979323846 / 180;
    const double c2 = std::cos(phi) * std::cos(phi), s2 = std::sin(phi) * std::sin(phi);
    const double expected = (a * ge * c2 + b * gp * s2) / std::sqrt(a * a * c2 + b * b * s2);
    EXPECT_NEAR(NormalGravity(lat, 0), expected, 1e-9) << "latitude " << lat;
  }
}

TEST(EarthTest, HeightCorrectionIsAboutMinus3Point086MicroGPerMetre) {
  // The free-air gradient near the surface is about -3.086e-6 s⁻² (TR8350.2 §4.2).
  const double gradient = (NormalGravity(45, 1000) - NormalGravity(45, 0)) / 1000;
  EXPECT_NEAR(gradient, -3.086e-6, 0.005e-6);
}

}  // namespace
}  // namespace imucal
