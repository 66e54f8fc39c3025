// The bounds of the methods' numeric options, and the one refusal of a value
// outside them. Each method's options struct checks itself with these (Check()),
// and every front end's field table takes its bounds from the same constants, so
// that a value is refused with the same words whichever way it came in.
#pragma once

#include <string>
#include <string_view>

#include "core/status.h"

namespace imucal {

struct Bounds {
  double min = 0, max = 0;
  bool Contains(double v) const { return v >= min && v <= max; }  // false for NaN
};

// An option's number as refusals, forms and help texts spell it: the shortest of
// up to 10 significant digits.
std::string OptionNumber(double value);

// kInvalidInput "field NAME: VALUE is outside MIN to MAX" unless `bounds` holds it.
Status CheckBounds(std::string_view field, double value, const Bounds& bounds);

// Where a run was made, shared by the methods that use it.
inline constexpr Bounds kLatitudeBounds{-90, 90};        // latitude_deg, geodetic
inline constexpr Bounds kHeightBounds{-1000, 10000};     // height_m above the WGS-84 ellipsoid
inline constexpr Bounds kGravityBounds{9.7, 9.9};        // gravity_m_s2: the Earth's surface is 9.76 to 9.84

}  // namespace imucal
