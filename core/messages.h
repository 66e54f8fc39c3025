// The pieces of messages that point into text: a field quoted, a byte in hex,
// "source:line:column", and printf-style numbers.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace imucal::text {

// A field quoted for an error message, cut to a readable length.
inline std::string Quote(std::string_view field) {
  constexpr std::size_t kMax = 24;
  std::string q(1, '\'');
  q.append(field.substr(0, kMax));
  if (field.size() > kMax) q.append("...");
  q.push_back('\'');
  return q;
}

// A byte as "0xHH", for messages about bytes that are not text.
inline std::string ByteHex(unsigned char b) {
  constexpr char kHex[] = "0123456789ABCDEF";
  return {'0', 'x', kHex[b >> 4], kHex[b & 15]};
}

// printf-style formatting for messages, checked against its arguments by the
// compiler (at most 255 bytes).
std::string Format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

// "source:line" and "source:line:column", the prefix of every parse error.
inline std::string Where(const std::string& source, int line) {
  return source + ":" + std::to_string(line);
}
inline std::string Where(const std::string& source, int line, std::size_t column) {
  return Where(source, line) + ":" + std::to_string(column);
}

}  // namespace imucal::text
