// RFC 3339 timestamps ("2024-03-14T10:22:01Z", "...+01:00", fractional seconds).
#pragma once

#include <string>
#include <string_view>

#include "core/status.h"

namespace imucal {

// Seconds since 1970-01-01T00:00:00Z. Errors say what part of `text` is wrong.
Result<double> ParseRfc3339(std::string_view text);

// UTC, whole seconds ("2024-03-14T10:22:01Z") or, with fraction_digits 3,
// milliseconds ("2024-03-14T10:22:01.250Z"); other values mean 0. A time outside
// the years 0000 to 9999 is written as the nearest of their ends, so every time
// written has RFC 3339's four-digit year.
std::string FormatRfc3339(double unix_s, int fraction_digits = 0);

// The system clock's time, in seconds since 1970-01-01T00:00:00Z.
double NowUnixSeconds();

}  // namespace imucal
