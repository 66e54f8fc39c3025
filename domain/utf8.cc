// UTF-8 validation and character boundaries (domain/utf8.h).
#include "domain/utf8.h"

#include <cstdint>

namespace imucal::utf8 {
namespace {

constexpr char kReplacement[] = "\xEF\xBF\xBD";  // U+FFFD

// The length of the well-formed sequence at `text[i]`, 0 when there is none, and
// its code point in `*code`.
std::size_t SequenceAt(std::string_view text, std::size_t i, char32_t* code) {
  const auto byte = [&](std::size_t k) { return static_cast<std::uint8_t>(text[k]); };
  const std::uint8_t b0 = byte(i);
  if (b0 < 0x80) {
    *code = b0;
    return 1;
  }
  std::size_t n;
  char32_t min;
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    n = 2, min = 0x80, *code = b0 & 0x1F;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    n = 3, min = 0x800, *code = b0 & 0x0F;
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    n = 4, min = 0x10000, *code = b0 & 0x07;
  } else {
    return 0;
  }
  if (i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    *code = (*code << 6) | (byte(i + k) & 0x3F);
  }
  if (*code < min || *code > 0x10FFFF || (*code >= 0xD800 && *code <= 0xDFFF)) return 0;
  return n;
}

// A code point that belongs to the character before it: combining marks
// (the Combining Diacritical Marks blocks), variation selectors, the zero-width
// joiner and emoji skin-tone modifiers.
bool Extends(char32_t c) {
  return (c >= 0x0300 && c <= 0x036F) || (c >= 0x1AB0 && c <= 0x1AFF) ||
         (c >= 0x1DC0 && c <= 0x1DFF) || (c >= 0x20D0 && c <= 0x20FF) ||
         (c >= 0xFE20 && c <= 0xFE2F) || (c >= 0xFE00 && c <= 0xFE0F) || c == 0x200D ||
         (c >= 0x1F3FB && c <= 0x1F3FF) || (c >= 0xE0100 && c <= 0xE01EF);
}

}  // namespace

std::string Valid(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    char32_t code;
    const std::size_t n = SequenceAt(text, i, &code);
    if (n == 0) {
      out += kReplacement;
      ++i;
    } else {
      out.append(text, i, n);
      i += n;
    }
  }
  return out;
}

std::optional<std::size_t> FirstInvalid(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    char32_t code;
    const std::size_t n = SequenceAt(text, i, &code);
    if (n == 0) return i;
    i += n;
  }
  return std::nullopt;
}

std::vector<std::size_t> CharacterBoundaries(std::string_view text) {
  std::vector<std::size_t> cuts = {0};
  bool joined = false;  // the last code point was a zero-width joiner
  for (std::size_t i = 0; i < text.size();) {
    char32_t code = 0;
    std::size_t n = SequenceAt(text, i, &code);
    if (n == 0) n = 1;  // not well-formed: each byte on its own
    if (i > 0 && !Extends(code) && !joined) cuts.push_back(i);
    joined = code == 0x200D;
    i += n;
  }
  if (text.size() > 0) cuts.push_back(text.size());
  return cuts;
}

}  // namespace imucal::utf8
