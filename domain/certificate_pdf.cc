// The certificate as PDF: A4 pages laid out with cairo's toy text API on its PDF
// surface, which embeds (subsets of) the DejaVu fonts it draws with.
#include <algorithm>
#include <numeric>
#include <unordered_map>

#include <cairo-pdf.h>
#include <cairo.h>

#include "domain/certificate.h"
#include "domain/utf8.h"

namespace imucal {
namespace {

constexpr double kPageWidth = 595.276, kPageHeight = 841.89;  // A4, points
constexpr double kMargin = 56, kBottom = kPageHeight - 64;
constexpr double kBodySize = 8.5, kLine = 11.5, kCellPad = 3;
constexpr double kLabelWidth = 165;

struct Canvas {
  cairo_t* cr;
  bool draw;  // false: a pass that only counts the pages
  int pages = 1, page_count = 0;
  double y = 0;
  std::string number;
};

void Font(cairo_t* cr, double size, bool bold) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

// Cairo refuses a string that is not UTF-8 (and then draws nothing more): what
// it is given has invalid bytes replaced.
double Width(cairo_t* cr, const std::string& s) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, !utf8::FirstInvalid(s) ? s.c_str() : utf8::Valid(s).c_str(), &e);
  return e.x_advance;
}

// `text` broken at spaces into lines of at most `width`, and a word wider than that
// between characters (a long hash or path; never inside a character, combining
// marks included). Cairo's toy text API neither kerns nor shapes, so a string's
// width is the sum of its characters': each distinct one is measured once, and a
// text is wrapped in time linear in its length.
std::vector<std::string> Wrap(cairo_t* cr, const std::string& raw, double width) {
  const std::string text = utf8::Valid(raw);
  const std::vector<std::size_t> cuts = utf8::CharacterBoundaries(text);
  std::unordered_map<std::string, double> widths;
  const auto width_of = [&](std::size_t k) {  // of the k-th character
    const std::string c = text.substr(cuts[k], cuts[k + 1] - cuts[k]);
    const auto [it, added] = widths.try_emplace(c, 0);
    if (added) it->second = Width(cr, c);
    return it->second;
  };
  const double space = Width(cr, " ");
  std::vector<std::string> lines;
  std::string line;
  double line_width = 0;
  for (std::size_t k = 0; k + 1 < cuts.size();) {
    // The next word: characters up to a space or the end.
    std::size_t end = k;
    double word_width = 0;
    while (end + 1 < cuts.size() && text[cuts[end]] != ' ') word_width += width_of(end++);
    const std::string word = text.substr(cuts[k], cuts[end] - cuts[k]);
    const double joined = line.empty() ? word_width : line_width + space + word_width;
    if (joined <= width) {
      if (!line.empty()) line += ' ';
      line += word;
      line_width = joined;
    } else {
      if (!line.empty()) lines.push_back(std::move(line));
      line.clear();
      line_width = 0;
      for (std::size_t c = k; c < end; ++c) {  // as many characters a line as fit, one at least
        const double w = width_of(c);
        if (!line.empty() && line_width + w > width) {
          lines.push_back(std::move(line));
          line.clear();
          line_width = 0;
        }
        line.append(text, cuts[c], cuts[c + 1] - cuts[c]);
        line_width += w;
      }
    }
    k = end + 1;  // past the space
  }
  if (!line.empty() || lines.empty()) lines.push_back(line);
  return lines;
}

void Text(Canvas& c, double x, double baseline, const std::string& s) {
  if (!c.draw) return;
  cairo_move_to(c.cr, x, baseline);
  cairo_show_text(c.cr, !utf8::FirstInvalid(s) ? s.c_str() : utf8::Valid(s).c_str());
}

// The running head and foot of a page; the font in use is kept.
void PageFrame(Canvas& c) {
  cairo_save(c.cr);
  Font(c.cr, 7.5, false);
  Text(c, kMargin, 34, "imucal - Calibration certificate " + c.number);
  const std::string page = "Page " + std::to_string(c.pages) + " of " + std::to_string(c.page_count);
  Text(c, kPageWidth - kMargin - Width(c.cr, page), 34, page);
  Text(c, kMargin, kPageHeight - 34, "The results relate only to the item calibrated.");
  if (c.draw) {
    cairo_set_line_width(c.cr, 0.5);
    cairo_move_to(c.cr, kMargin, 40);
    cairo_line_to(c.cr, kPageWidth - kMargin, 40);
    cairo_stroke(c.cr);
  }
  cairo_restore(c.cr);
  c.y = kMargin + 8;
}

// Room for `height` more points on this page, else a new page.
void Need(Canvas& c, double height) {
  if (c.y + height <= kBottom) return;
  if (c.draw) cairo_show_page(c.cr);
  ++c.pages;
  PageFrame(c);
}

void Paragraph(Canvas& c, const std::string& text, double x, double width) {
  Font(c.cr, kBodySize, false);
  for (const std::string& line : Wrap(c.cr, text, width)) {
    Need(c, kLine);
    c.y += kLine;
    Text(c, x, c.y - 3, line);
  }
}

void Fields(Canvas& c, const std::vector<std::pair<std::string, std::string>>& fields) {
  const double value_x = kMargin + kLabelWidth;
  const double value_width = kPageWidth - kMargin - value_x;
  // The lines a page holds: a longer value is continued on the next page.
  const auto page_lines = static_cast<std::size_t>((kBottom - kMargin - 8) / kLine);
  for (const auto& [label, value] : fields) {
    Font(c.cr, kBodySize, false);
    const std::vector<std::string> lines = Wrap(c.cr, value, value_width);
    Need(c, kLine * static_cast<double>(std::min(lines.size(), page_lines)));
    Font(c.cr, kBodySize, true);
    Text(c, kMargin, c.y + kLine - 3, label);
    Font(c.cr, kBodySize, false);
    for (const std::string& line : lines) {
      Need(c, kLine);
      c.y += kLine;
      Text(c, value_x, c.y - 3, line);
    }
  }
}

// Column widths: each column's widest cell, the first (names) shrunk to fit the page.
std::vector<double> ColumnWidths(cairo_t* cr, const CertificateSection& s, double total) {
  std::vector<double> w(s.columns.size(), 0);
  Font(cr, kBodySize, true);
  for (std::size_t i = 0; i < s.columns.size(); ++i) w[i] = Width(cr, s.columns[i]) + 2 * kCellPad;
  Font(cr, kBodySize, false);
  for (const auto& row : s.rows) {
    for (std::size_t i = 0; i < row.size() && i < w.size(); ++i) {
      w[i] = std::max(w[i], Width(cr, row[i]) + 2 * kCellPad);
    }
  }
  const double sum = std::accumulate(w.begin(), w.end(), 0.0);
  if (sum > total) {
    const std::size_t widest = static_cast<std::size_t>(std::max_element(w.begin(), w.end()) - w.begin());
    w[widest] = std::max(60.0, w[widest] - (sum - total));
  }
  return w;
}

void Row(Canvas& c, const std::vector<std::string>& cells, const std::vector<double>& widths,
         bool header) {
  Font(c.cr, kBodySize, header);
  std::vector<std::vector<std::string>> wrapped;
  std::size_t lines = 1;
  for (std::size_t i = 0; i < widths.size(); ++i) {
    wrapped.push_back(Wrap(c.cr, i < cells.size() ? cells[i] : "", widths[i] - 2 * kCellPad));
    lines = std::max(lines, wrapped.back().size());
  }
  const double height = kLine * static_cast<double>(lines) + 2;
  Need(c, height);
  double x = kMargin;
  for (std::size_t i = 0; i < widths.size(); ++i) {
    if (c.draw) {
      cairo_set_line_width(c.cr, 0.3);
      cairo_rectangle(c.cr, x, c.y, widths[i], height);
      cairo_stroke(c.cr);
    }
    for (std::size_t l = 0; l < wrapped[i].size(); ++l) {
      Text(c, x + kCellPad, c.y + kLine * static_cast<double>(l + 1) - 2, wrapped[i][l]);
    }
    x += widths[i];
  }
  c.y += height;
}

void Layout(Canvas& c, const CertificateContent& content) {
  PageFrame(c);
  Font(c.cr, 16, true);
  c.y += 18;
  Text(c, kMargin, c.y, content.title);
  Font(c.cr, 11, false);
  c.y += 16;
  Text(c, kMargin, c.y, content.number);
  c.y += 6;
  const double width = kPageWidth - 2 * kMargin;
  for (const CertificateSection& s : content.sections) {
    Need(c, 3 * kLine);
    c.y += 12;
    Font(c.cr, 11, true);
    c.y += 11;
    Text(c, kMargin, c.y, s.heading);
    c.y += 4;
    Fields(c, s.fields);
    if (!s.columns.empty()) {
      c.y += 4;
      const std::vector<double> widths = ColumnWidths(c.cr, s, width);
      Row(c, s.columns, widths, true);
      for (const auto& row : s.rows) Row(c, row, widths, false);
    }
    for (const std::string& p : s.paragraphs) {
      c.y += 3;
      Paragraph(c, p, kMargin, width);
    }
  }
}

cairo_status_t Append(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

Result<std::string> CertificatePdf(const CertificateContent& content) {
  // Pass 1 counts the pages ("Page k of N"), measuring text on a scratch surface.
  int page_count = 0;
  {
    cairo_surface_t* scratch = cairo_image_surface_create(CAIRO_FORMAT_A8, 1, 1);
    cairo_t* cr = cairo_create(scratch);
    Canvas count{cr, false, 1, 0, 0, content.number};
    Layout(count, content);
    page_count = count.pages;
    cairo_destroy(cr);
    cairo_surface_destroy(scratch);
  }
  std::string pdf;
  cairo_surface_t* surface = cairo_pdf_surface_create_for_stream(Append, &pdf, kPageWidth, kPageHeight);
  cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_TITLE,
                                 ("Calibration certificate " + content.number).c_str());
  cairo_pdf_surface_set_metadata(surface, CAIRO_PDF_METADATA_CREATOR, "imucal");
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 0, 0, 0);
  Canvas page{cr, true, 1, page_count, 0, content.number};
  Layout(page, content);
  cairo_show_page(cr);
  const cairo_status_t status = cairo_status(cr);
  cairo_destroy(cr);
  cairo_surface_finish(surface);
  const cairo_status_t finished = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS || finished != CAIRO_STATUS_SUCCESS) {
    return Status::Internal(std::string("cairo: ") +
                            cairo_status_to_string(status != CAIRO_STATUS_SUCCESS ? status : finished));
  }
  return pdf;
}

}  // namespace imucal
