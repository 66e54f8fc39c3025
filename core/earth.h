// Earth models: WGS-84 normal gravity and Earth rotation rate.
#pragma once

namespace imucal {

// WGS-84 angular velocity of the Earth, rad/s (NIMA TR8350.2, table 3.1).
inline constexpr double kEarthRate_rad_s = 7.292115e-5;

// WGS-84 normal gravity, m/s², at geodetic latitude `latitude_deg` and height
// `height_m` above the ellipsoid: Somigliana's closed formula (NIMA TR8350.2
// eq. 4-1) with the second-order height correction (eq. 4-3).
// Preconditions: |latitude_deg| <= 90.
double NormalGravity(double latitude_deg, double height_m);

}  // namespace imucal
