// Line cursor and number parsing shared by the text readers (no allocation per field).
#pragma once

#include <charconv>
#include <cmath>
#include <cstring>
#include <string>
#include <string_view>

namespace imucal::text {

// Walks the lines of a text: skips a leading UTF-8 BOM, strips LF / CRLF endings,
// counts lines from 1.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : rest_(text) {
    if (rest_.substr(0, 3) == "\xEF\xBB\xBF") rest_.remove_prefix(3);
  }

  // Sets *line to the next line; false when the text is used up.
  bool Next(std::string_view* line) {
    if (rest_.empty()) return false;
    const char* begin = rest_.data();
    const void* nl = std::memchr(begin, '\n', rest_.size());
    std::size_t length = nl ? static_cast<const char*>(nl) - begin : rest_.size();
    rest_.remove_prefix(nl ? length + 1 : length);
    if (length > 0 && begin[length - 1] == '\r') --length;
    *line = std::string_view(begin, length);
    ++line_number_;
    return true;
  }

  int line_number() const { return line_number_; }

 private:
  std::string_view rest_;
  int line_number_ = 0;
};

inline bool IsBlank(char c) { return c == ' ' || c == '\t'; }

inline std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsBlank(s.back())) s.remove_suffix(1);
  return s;
}

// Parses a field that must hold one finite decimal number and nothing else
// (a leading '+' is allowed). Returns false otherwise.
inline bool ParseDouble(std::string_view field, double* out) {
  const char* begin = field.data();
  const char* end = begin + field.size();
  if (begin != end && *begin == '+') ++begin;
  auto [ptr, ec] = std::from_chars(begin, end, *out);
  return ec == std::errc() && ptr == end && std::isfinite(*out);
}

// A field quoted for an error message, cut to a readable length.
inline std::string Quote(std::string_view field) {
  constexpr std::size_t kMax = 24;
  std::string q(1, '\'');
  q.append(field.substr(0, kMax));
  if (field.size() > kMax) q.append("...");
  q.push_back('\'');
  return q;
}

// "source:line" and "source:line:column", the prefix of every parse error.
inline std::string Where(const std::string& source, int line) {
  return source + ":" + std::to_string(line);
}
inline std::string Where(const std::string& source, int line, std::size_t column) {
  return Where(source, line) + ":" + std::to_string(column);
}

}  // namespace imucal::text
