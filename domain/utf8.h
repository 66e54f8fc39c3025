// UTF-8 text: where it is not well-formed (the upload form refuses it there), with
// invalid bytes replaced (as the certificate draws it), and cut into the characters
// a reader sees (a code point with the combining marks, variation selectors and
// zero-width joins that follow it), where a line may break.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace imucal::utf8 {

// `text` with each byte that does not begin or continue a well-formed UTF-8
// sequence (RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF)
// replaced by U+FFFD.
std::string Valid(std::string_view text);

// The offset of the first byte of `text` that begins or continues no well-formed
// sequence; nullopt when `text` is UTF-8 (Valid would return it unchanged).
std::optional<std::size_t> FirstInvalid(std::string_view text);

// The byte offsets at which `text` (well-formed) may be cut without splitting a
// character as a reader sees it: 0, each boundary, and text.size().
std::vector<std::size_t> CharacterBoundaries(std::string_view text);

}  // namespace imucal::utf8
