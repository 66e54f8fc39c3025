// Line cursor and number parsing shared by the text readers (no allocation per field),
// and the formatting of messages that point into text.
#pragma once

#include <sys/mman.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"

namespace imucal::text {

// Walks the lines of a text: skips a leading UTF-8 BOM, strips LF / CRLF endings,
// counts lines from 1. A cursor over a later part of a text, after its first
// `lines_before` lines, counts on from there (and a BOM there is text).
class LineCursor {
 public:
  explicit LineCursor(std::string_view text, int lines_before = 0)
      : rest_(text), line_number_(lines_before) {
    if (lines_before == 0 && rest_.substr(0, 3) == "\xEF\xBB\xBF") rest_.remove_prefix(3);
  }

  // Sets *line to the next line; false when the text is used up.
  bool Next(std::string_view* line) {
    if (rest_.empty()) return false;
    const char* begin = rest_.data();
    const void* nl = std::memchr(begin, '\n', rest_.size());
    std::size_t length = nl ? static_cast<const char*>(nl) - begin : rest_.size();
    rest_.remove_prefix(nl ? length + 1 : length);
    terminated_ = nl != nullptr;
    if (length > 0 && begin[length - 1] == '\r') --length;
    *line = std::string_view(begin, length);
    ++line_number_;
    return true;
  }

  int line_number() const { return line_number_; }
  // Whether the line Next gave last ended in a newline (only a file's last line
  // may not: a writer that was stopped mid-line leaves it so).
  bool terminated() const { return terminated_; }

 private:
  std::string_view rest_;
  int line_number_ = 0;
  bool terminated_ = true;
};

// Cuts a text that arrives in pieces of any size (a file read through a reused
// buffer) into runs of whole lines, each handed to `read` as a LineCursor that
// numbers its lines on from the runs before. A line split between pieces is kept
// until its end arrives; Finish hands over the text's last line when it has no
// newline. `read` returns a Status: the first error ends the text, and Add and
// Finish return it again from then on.
class PieceLines {
 public:
  template <typename Read>
  Status Add(std::string_view piece, Read&& read) {
    if (!error_.ok()) return error_;
    started_ = started_ || !piece.empty();
    if (!carry_.empty()) {
      const void* nl = std::memchr(piece.data(), '\n', piece.size());
      if (nl == nullptr) {
        carry_.append(piece);
        return Status::Ok();
      }
      const std::size_t head = static_cast<const char*>(nl) - piece.data() + 1;
      carry_.append(piece.substr(0, head));
      piece.remove_prefix(head);
      if (!Run(carry_, read)) return error_;
    }
    const std::size_t last = piece.rfind('\n');
    if (last == std::string_view::npos) {
      carry_.assign(piece);
      return Status::Ok();
    }
    Run(piece.substr(0, last + 1), read);
    carry_.assign(piece.substr(last + 1));
    return error_;
  }

  template <typename Read>
  Status Finish(Read&& read) {
    if (!error_.ok() || carry_.empty()) return error_;
    const std::string last = std::move(carry_);
    carry_.clear();
    Run(last, read);
    return error_;
  }

  // Whether any byte has arrived.
  bool started() const { return started_; }

 private:
  // Whether `read` took the lines without an error.
  template <typename Read>
  bool Run(std::string_view lines, Read& read) {
    LineCursor cursor(lines, lines_);
    error_ = read(cursor);
    lines_ = cursor.line_number();
    return error_.ok();
  }

  std::string carry_;
  int lines_ = 0;
  bool started_ = false;
  Status error_;
};

// How many rows a text of `text_bytes` will have, from the length of its first
// rows: a reader counts its rows and, on the one that completes the sample,
// reserves its columns once, with a margin (capacity never touched costs no
// memory), instead of growing them by copying.
class RowEstimate {
 public:
  explicit RowEstimate(std::size_t text_bytes) : text_bytes_(text_bytes) {}

  // Counts a row of `bytes` (its newline included); true on the row after which
  // the columns are to be reserved for rows() rows.
  bool Count(std::size_t bytes) {
    if (rows_ >= kSampleRows) return false;
    bytes_ += bytes;
    return ++rows_ == kSampleRows && text_bytes_ > 0;
  }
  std::size_t rows() const {
    return static_cast<std::size_t>(1.1 * static_cast<double>(rows_) * static_cast<double>(text_bytes_) /
                                    static_cast<double>(bytes_)) + 16;
  }

 private:
  static constexpr std::size_t kSampleRows = 64;
  std::size_t text_bytes_;
  std::size_t rows_ = 0;
  std::size_t bytes_ = 0;
};

// Reserves a column for `rows` values. A large one is asked to be backed by huge
// pages (Linux's transparent huge pages, where enabled for such requests), the
// whole 2 MiB pages inside it: filling millions of samples then takes a page
// fault per 2 MiB instead of per 4 KiB.
inline void ReserveColumn(std::vector<double>* column, std::size_t rows) {
  column->reserve(rows);
#ifdef MADV_HUGEPAGE  // Linux; elsewhere the column takes pages as they come
  constexpr std::uintptr_t kHuge = 2 << 20;
  const std::size_t bytes = column->capacity() * sizeof(double);
  if (bytes < 4 * kHuge) return;
  const auto data = reinterpret_cast<std::uintptr_t>(column->data());
  const std::uintptr_t begin = (data + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (data + bytes) & ~(kHuge - 1);
  if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
}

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

// printf-style formatting of up to four numbers, for messages.
inline std::string Format(const char* fmt, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c, d);
  return buf;
}

// "source:line" and "source:line:column", the prefix of every parse error.
inline std::string Where(const std::string& source, int line) {
  return source + ":" + std::to_string(line);
}
inline std::string Where(const std::string& source, int line, std::size_t column) {
  return Where(source, line) + ":" + std::to_string(column);
}

}  // namespace imucal::text
