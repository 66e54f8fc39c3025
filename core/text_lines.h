// The lines of a text for the readers, without an allocation per line: a cursor
// over a text held whole (LineCursor), and the cutting of a text that arrives in
// pieces into runs of whole lines (PieceLines).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>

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

}  // namespace imucal::text
