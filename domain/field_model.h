// The local geomagnetic field from the World Magnetic Model 2025 (NOAA NCEI and
// BGS; domain/data/), evaluated with GeographicLib's MagneticModel: what a
// magnetometer's calibration compares its measured field strength and dip with.
#pragma once

#include "core/status.h"

namespace imucal {

struct LocalField {
  double north_nt = 0, east_nt = 0, down_nt = 0;  // X, Y, Z
  double total_intensity_nt = 0;                    // F
  double horizontal_intensity_nt = 0;               // H
  double declination_deg = 0;                       // D, east of true north
  double inclination_deg = 0;                       // I, below the horizontal
};

// The field at a geodetic latitude and longitude (degrees), a height above the
// WGS-84 ellipsoid (metres) and a decimal year. kInvalidInput naming the field out
// of range: latitude beyond ±90, longitude beyond ±180, height outside the model's
// −1 km to 850 km, a year outside its 2025.0 to 2030.0.
Result<LocalField> Wmm2025Field(double latitude_deg, double longitude_deg, double height_m,
                                double decimal_year);

}  // namespace imucal
