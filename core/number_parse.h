// The numbers of a text: blanks and trimming, and the parsing of decimal fields
// (an exact fast path for the plain decimals IMU loggers write).
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace imucal::text {

inline bool IsBlank(char c) { return c == ' ' || c == '\t'; }

inline std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsBlank(s.back())) s.remove_suffix(1);
  return s;
}

// Parses the finite decimal number that starts at p (a leading '+' is allowed)
// and returns where it ends, or nullptr when none starts there. Plain decimals of
// at most 15 digits, the form every IMU logger writes, take Clinger's exact fast
// path (an integer below 2^53 divided by an exact power of ten rounds correctly);
// anything else goes to std::from_chars.
inline const char* ParseNumberPrefix(const char* p, const char* end, double* out) {
  static constexpr double kPow10[] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
  const char* const start = p;
  const bool negative = p != end && *p == '-';
  if (p != end && (*p == '-' || *p == '+')) ++p;
  std::uint64_t mantissa = 0;
  const auto read_digits = [&] {
    const char* const first = p;
    while (p != end && static_cast<unsigned>(*p - '0') < 10) mantissa = mantissa * 10 + (*p++ - '0');
    return p - first;
  };
  const long integer_digits = read_digits();
  long decimals = 0;
  if (p != end && *p == '.') {
    ++p;
    decimals = read_digits();
  }
  const long digits = integer_digits + decimals;
  if (digits > 0 && digits <= 15 && (p == end || (*p != 'e' && *p != 'E'))) {
    const double v = static_cast<double>(mantissa) / kPow10[decimals];
    *out = negative ? -v : v;
    return p;
  }
  const char* begin = start;
  if (begin != end && *begin == '+' && ++begin != end && *begin == '-') return nullptr;
  auto [ptr, ec] = std::from_chars(begin, end, *out);
  return ec == std::errc() && std::isfinite(*out) ? ptr : nullptr;
}

// Parses a field that must hold one finite decimal number and nothing else.
inline bool ParseDouble(std::string_view field, double* out) {
  const char* const end = field.data() + field.size();
  return ParseNumberPrefix(field.data(), end, out) == end;
}

}  // namespace imucal::text
