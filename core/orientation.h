// Orientation of a six-position pose: which body axis points up, and its sign.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace imucal {

struct Orientation {
  int axis = 2;  // 0 = x, 1 = y, 2 = z
  int sign = 1;  // +1: the axis points up (reads +g); -1: down

  // 0..5 in the order +x, -x, +y, -y, +z, -z.
  int index() const { return 2 * axis + (sign > 0 ? 0 : 1); }
  static Orientation FromIndex(int index) { return {index / 2, index % 2 == 0 ? 1 : -1}; }
  friend bool operator==(Orientation, Orientation) = default;
};

// "+x" ... "-z".
inline std::string Name(Orientation o) {
  return std::string(1, o.sign > 0 ? '+' : '-') + static_cast<char>('x' + o.axis);
}

// Accepts "+x" ... "-z" (also upper case); nullopt otherwise.
inline std::optional<Orientation> ParseOrientation(std::string_view s) {
  if (s.size() != 2 || (s[0] != '+' && s[0] != '-')) return std::nullopt;
  const char a = static_cast<char>(s[1] | 0x20);
  if (a < 'x' || a > 'z') return std::nullopt;
  return Orientation{a - 'x', s[0] == '+' ? 1 : -1};
}

}  // namespace imucal
