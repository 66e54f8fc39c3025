// Parses "t x y z" text into a TriaxialSeries, and writes it back.
#include "core/triaxial_reader.h"

#include <cstdio>

#include "core/column_reserve.h"
#include "core/messages.h"
#include "core/number_parse.h"
#include "core/text_lines.h"

namespace imucal {

struct TriaxialTextReader::State {
  explicit State(std::size_t size_hint) : estimate(size_hint) {}
  Status ReadLines(text::LineCursor& lines);

  TriaxialSeries series;
  double to_si = 1;
  text::RowEstimate estimate;
  text::PieceLines pieces;
};

Status TriaxialTextReader::State::ReadLines(text::LineCursor& lines) {
  static constexpr const char* kFieldNames[4] = {"t", "x", "y", "z"};
  const std::string& source = series.source;
  std::string_view line;
  while (lines.Next(&line)) {
    const char* const begin = line.data();
    const char* const end = begin + line.size();
    const char* p = begin;
    while (p != end && text::IsBlank(*p)) ++p;
    if (p == end || *p == '#' || (end - p >= 2 && p[0] == '/' && p[1] == '/')) continue;
    double values[4];
    for (int i = 0; i < 4; ++i) {
      while (p != end && text::IsBlank(*p)) ++p;
      if (p == end) {
        return Status::InvalidInput(text::Where(source, lines.line_number()) + ": row has " +
                                    std::to_string(i) +
                                    " fields, expected 4 (t x y z; a truncated row?)");
      }
      const char* q = p;
      while (q != end && !text::IsBlank(*q)) ++q;
      const std::string_view field(p, q - p);
      if (!text::ParseDouble(field, &values[i])) {
        return Status::InvalidInput(text::Where(source, lines.line_number(), p - begin + 1) +
                                    ": field " + kFieldNames[i] + ": " + text::Quote(field) +
                                    " is not a finite number");
      }
      p = q;
    }
    while (p != end && text::IsBlank(*p)) ++p;
    if (p != end) {
      return Status::InvalidInput(text::Where(source, lines.line_number(), p - begin + 1) +
                                  ": more than 4 fields (expected t x y z)");
    }
    series.time_s.push_back(values[0]);
    for (int a = 0; a < 3; ++a) series.axes[a].push_back(values[a + 1] * to_si);
    if (estimate.Count(line.size() + 1)) {
      text::ReserveColumn(&series.time_s, estimate.rows());
      for (std::vector<double>& axis : series.axes) text::ReserveColumn(&axis, estimate.rows());
    }
  }
  return Status::Ok();
}

TriaxialTextReader::TriaxialTextReader(const std::string& source, double to_si,
                                       std::size_t size_hint)
    : state_(std::make_unique<State>(size_hint)) {
  state_->series.source = source;
  state_->to_si = to_si;
}

TriaxialTextReader::TriaxialTextReader(TriaxialTextReader&&) noexcept = default;
TriaxialTextReader::~TriaxialTextReader() = default;

Status TriaxialTextReader::Add(std::string_view piece) {
  State& s = *state_;
  return s.pieces.Add(piece, [&s](text::LineCursor& lines) { return s.ReadLines(lines); });
}

Result<TriaxialSeries> TriaxialTextReader::Finish() {
  State& s = *state_;
  if (Status read = s.pieces.Finish([&s](text::LineCursor& lines) { return s.ReadLines(lines); });
      !read.ok()) {
    return read;
  }
  if (s.series.size() == 0) {
    return Status::InvalidInput(s.series.source + ": no data rows (expected lines of t x y z)");
  }
  return std::move(s.series);
}

Result<TriaxialSeries> ReadTriaxialText(std::string_view file_text, const std::string& source,
                                        double to_si) {
  TriaxialTextReader reader(source, to_si, file_text.size());
  if (Status s = reader.Add(file_text); !s.ok()) return s;
  return reader.Finish();
}

std::string WriteTriaxialText(const TriaxialSeries& series) {
  std::string text;
  char line[128];
  for (std::size_t i = 0; i < series.size(); ++i) {
    std::snprintf(line, sizeof line, "%.6f %.9g %.9g %.9g\n", series.time_s[i],
                  series.axes[0][i], series.axes[1][i], series.axes[2][i]);
    text += line;
  }
  return text;
}

}  // namespace imucal
