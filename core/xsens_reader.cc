// Parses Xsens MT Manager text exports and named-column CSV into a Recording.
#include "core/xsens_reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <vector>

#include "core/column_reserve.h"
#include "core/messages.h"
#include "core/number_parse.h"
#include "core/text_lines.h"

namespace imucal {
namespace {

using text::Quote;
using text::Where;

// What a column holds. Channels first, in Recording::channels order.
enum Role { kAccX, kAccY, kAccZ, kGyrX, kGyrY, kGyrZ, kTime, kTicks, kTemperature,
            kRoleCount };

struct RoleNames {
  Role role;
  std::initializer_list<std::string_view> names;  // lower case
};

const RoleNames kRoleNames[] = {
    {kAccX, {"acc_x", "accel_x", "accx", "ax"}},
    {kAccY, {"acc_y", "accel_y", "accy", "ay"}},
    {kAccZ, {"acc_z", "accel_z", "accz", "az"}},
    {kGyrX, {"gyr_x", "gyro_x", "gyrx", "gx"}},
    {kGyrY, {"gyr_y", "gyro_y", "gyry", "gy"}},
    {kGyrZ, {"gyr_z", "gyro_z", "gyrz", "gz"}},
    {kTime, {"time", "time_s", "t", "timestamp"}},
    {kTicks, {"sampletimefine"}},
    {kTemperature, {"temperature", "temp"}},
};

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

int RoleOf(std::string_view column_name) {
  const std::string name = Lower(text::Trim(column_name));
  for (const RoleNames& r : kRoleNames) {
    if (std::find(r.names.begin(), r.names.end(), name) != r.names.end()) return r.role;
  }
  return -1;
}

// A space-delimited file separates fields by runs of blanks; the others by one
// delimiter character each.
char DetectDelimiter(std::string_view column_line) {
  for (char d : {'\t', ',', ';'}) {
    if (column_line.find(d) != std::string_view::npos) return d;
  }
  return ' ';
}

struct Field {
  std::string_view text;
  std::size_t column;  // 1-based character position, for messages
};

std::vector<Field> SplitFields(std::string_view line, char delimiter) {
  std::vector<Field> fields;
  const char* const begin = line.data();
  const char* const end = begin + line.size();
  const char* p = begin;
  while (true) {
    if (delimiter == ' ') {
      while (p != end && text::IsBlank(*p)) ++p;
      if (p == end) return fields;
    }
    const char* q = p;
    while (q != end && (delimiter == ' ' ? !text::IsBlank(*q) : *q != delimiter)) ++q;
    fields.push_back({std::string_view(p, q - p), static_cast<std::size_t>(p - begin + 1)});
    if (q == end) return fields;
    p = delimiter == ' ' ? q : q + 1;
  }
}

// The longest DeviceId or ProductCode kept: Xsens writes 8 hex digits and codes
// such as "MTi-G-710-2A8G4"; longer text is not one, and would be printed on every
// certificate of the device.
constexpr std::size_t kMaxIdentityBytes = 64;

// An identity fact's value: printable ASCII, at most kMaxIdentityBytes.
Status CheckIdentity(std::string_view name, std::string_view value, std::string_view line,
                     const std::string& source, int line_number) {
  const std::size_t column = static_cast<std::size_t>(value.data() - line.data()) + 1;
  if (value.size() > kMaxIdentityBytes) {
    return Status::InvalidInput(Where(source, line_number, column) + ": " + std::string(name) +
                                " is " + std::to_string(value.size()) + " bytes long; at most " +
                                std::to_string(kMaxIdentityBytes) + " are accepted");
  }
  for (std::size_t i = 0; i < value.size(); ++i) {
    const auto b = static_cast<unsigned char>(value[i]);
    if (b < 0x20 || b > 0x7e) {
      return Status::InvalidInput(Where(source, line_number, column + i) + ": " +
                                  std::string(name) +
                                  " holds a byte that is not printable ASCII (" +
                                  text::ByteHex(b) + ")");
    }
  }
  return Status::Ok();
}

Status ReadHeaderFact(std::string_view whole, const std::string& source, int line_number,
                      Recording* rec) {
  std::string_view line = whole.substr(whole[0] == '#' ? 1 : 2);
  const std::size_t colon = line.find(':');
  if (colon == std::string_view::npos) return Status::Ok();
  const std::string key = Lower(text::Trim(line.substr(0, colon)));
  const std::string_view value = text::Trim(line.substr(colon + 1));
  if (key == "deviceid" || key == "productcode") {
    const bool device = key == "deviceid";
    if (Status s = CheckIdentity(device ? "DeviceId" : "ProductCode", value, whole, source,
                                 line_number);
        !s.ok()) {
      return s;
    }
    (device ? rec->device_id : rec->product_code) = std::string(value);
  } else if (key == "update rate") {
    // "100.0Hz": the number before the unit.
    std::size_t n = 0;
    while (n < value.size() && (std::isdigit(static_cast<unsigned char>(value[n])) ||
                                value[n] == '.')) {
      ++n;
    }
    double rate = 0;
    if (text::ParseDouble(value.substr(0, n), &rate) && rate > 0) rec->update_rate_hz = rate;
  }
  return Status::Ok();
}

bool IsHeaderLine(std::string_view line) {
  return line.substr(0, 2) == "//" || line.substr(0, 1) == "#";
}

std::string Describe(Role role) {
  for (const RoleNames& r : kRoleNames) {
    if (r.role != role) continue;
    std::string s;
    for (std::string_view n : r.names) s += (s.empty() ? "" : ", ") + std::string(n);
    return s;
  }
  return "";
}

// Xsens SampleTimeFine counts 10 kHz ticks in an unsigned 32-bit counter.
void TicksToSeconds(std::vector<double>* ticks) {
  constexpr double kWrap = 4294967296.0;
  double offset = 0;
  double previous = -1;
  for (double& t : *ticks) {
    if (std::isnan(t)) continue;
    if (previous >= 0 && t + offset < previous - kWrap / 2) offset += kWrap;
    t += offset;
    previous = t;
    t *= 1e-4;
  }
}

// Whether [p, end) starts with the token NaN (any case), as MT Manager writes for a
// value it does not have.
bool IsNanToken(const char* p, const char* end) {
  return end - p >= 3 && (p[0] | 0x20) == 'n' && (p[1] | 0x20) == 'a' && (p[2] | 0x20) == 'n';
}

}  // namespace

struct XsensTextReader::State {
  explicit State(std::size_t size_hint) : estimate(size_hint) {}

  Recording rec;
  InputUnits units;
  ReadColumns columns;
  text::RowEstimate estimate;
  text::PieceLines pieces;
  int column_line = 0;  // the column-name line's number; 0 until it is read
  char delimiter = ' ';
  std::vector<int> role_of_field;  // -1: not read
  int last_needed = 0;             // the last field read
  bool ticks = false;              // the time is SampleTimeFine's
  std::vector<double> tick_values;
  std::vector<double>* target[kRoleCount] = {};
  std::size_t taken = 0;  // rows moved out by TakeRows

  Status ReadLines(text::LineCursor& lines);
  void ToSI(Recording& r) const {
    const double accel_si = imucal::ToSI(units.accel);
    const double gyro_si = imucal::ToSI(units.gyro);
    for (int c = 0; c < kChannelCount; ++c) {
      const double k = c < 3 ? accel_si : gyro_si;
      if (k != 1.0) {
        for (double& v : r.channels[c]) v *= k;
      }
    }
  }
  Status ReadColumnNames(std::string_view line, int line_number);
  template <char kDelimiter>
  Status ReadRows(text::LineCursor& lines);
};

Status XsensTextReader::State::ReadLines(text::LineCursor& lines) {
  std::string_view line;
  while (column_line == 0) {
    if (!lines.Next(&line)) return Status::Ok();
    if (text::Trim(line).empty()) continue;
    if (IsHeaderLine(line)) {
      if (Status s = ReadHeaderFact(line, rec.source, lines.line_number(), &rec); !s.ok()) {
        return s;
      }
      continue;
    }
    if (Status s = ReadColumnNames(line, lines.line_number()); !s.ok()) return s;
  }
  switch (delimiter) {
    case '\t': return ReadRows<'\t'>(lines);
    case ',': return ReadRows<','>(lines);
    case ';': return ReadRows<';'>(lines);
    default: return ReadRows<' '>(lines);
  }
}

Status XsensTextReader::State::ReadColumnNames(std::string_view line, int line_number) {
  const std::string& source = rec.source;
  delimiter = DetectDelimiter(line);
  int field_of_role[kRoleCount];
  std::fill(std::begin(field_of_role), std::end(field_of_role), -1);
  const std::vector<Field> names = SplitFields(line, delimiter);
  for (std::size_t index = 0; index < names.size(); ++index) {
    const int role = RoleOf(names[index].text);
    if (role >= 0 && field_of_role[role] >= 0) {
      return Status::InvalidInput(
          Where(source, line_number, names[index].column) + ": column " +
          Quote(text::Trim(names[index].text)) + " (field " + std::to_string(index + 1) +
          ") repeats field " + std::to_string(field_of_role[role] + 1));
    }
    if (role >= 0) field_of_role[role] = static_cast<int>(index);
    role_of_field.push_back(role);
  }
  const auto skip = [&](int role) {
    if (field_of_role[role] < 0) return;
    role_of_field[field_of_role[role]] = -1;
    field_of_role[role] = -1;
  };
  if (field_of_role[kTime] >= 0) skip(kTicks);  // seconds win over ticks
  if (columns.time == ReadColumns::Time::kSkip ||
      (columns.time == ReadColumns::Time::kWithoutRate && rec.update_rate_hz)) {
    skip(kTime);
    skip(kTicks);
  }
  if (!columns.temperature) skip(kTemperature);
  for (int role = kAccX; role <= kGyrZ; ++role) {
    if (field_of_role[role] < 0) {
      return Status::InvalidInput(
          Where(source, line_number) + ": no column for " + kChannelNames[role] +
          " (looked for " + Describe(static_cast<Role>(role)) + ") in the column-name line " +
          Quote(line));
    }
  }
  for (int c = 0; c < kChannelCount; ++c) target[c] = &rec.channels[c];
  target[kTime] = &rec.time_s;
  target[kTicks] = &tick_values;
  target[kTemperature] = &rec.temperature_c;
  ticks = field_of_role[kTicks] >= 0;
  for (int f : field_of_role) last_needed = std::max(last_needed, f);
  for (int role = 0; role < kRoleCount; ++role) {
    if (field_of_role[role] < 0) target[role] = nullptr;
  }
  column_line = line_number;
  return Status::Ok();
}

// Reads rows: field i goes to *target[role_of_field[i]] for the fields up to
// last_needed. Each field is scanned once; a needed one is parsed where it stands.
// kDelimiter ' ' stands for runs of blanks.
template <char kDelimiter>
Status XsensTextReader::State::ReadRows(text::LineCursor& lines) {
  const std::string& source = rec.source;
  const std::size_t column_count = role_of_field.size();
  constexpr bool kBlanks = kDelimiter == ' ';
  const auto is_separator = [](char c) { return kBlanks ? text::IsBlank(c) : c == kDelimiter; };
  const auto is_padding = [](char c) { return text::IsBlank(c) && c != kDelimiter; };
  std::string_view line;
  while (lines.Next(&line)) {
    if (line.empty() || IsHeaderLine(line) || text::Trim(line).empty()) continue;
    const char* const begin = line.data();
    const char* const end = begin + line.size();
    const char* p = begin;
    int fields = 0;
    while (fields <= last_needed) {
      if constexpr (kBlanks) {
        while (p != end && text::IsBlank(*p)) ++p;
        if (p == end) break;
      }
      const char* const field_begin = p;
      if (const int role = role_of_field[fields]; role >= 0) {
        if constexpr (!kBlanks) {
          while (p != end && is_padding(*p)) ++p;
        }
        double value = std::numeric_limits<double>::quiet_NaN();
        const char* after = p;
        if (IsNanToken(p, end)) {
          after = p + 3;  // a missing value, as an empty field is
        } else if (p != end && !is_separator(*p)) {
          after = text::ParseNumberPrefix(p, end, &value);
        }
        if constexpr (!kBlanks) {
          if (after != nullptr) {
            while (after != end && is_padding(*after)) ++after;
          }
        }
        if (after == nullptr || (after != end && !is_separator(*after))) {
          const char* field_end = field_begin;
          while (field_end != end && !is_separator(*field_end)) ++field_end;
          return Status::InvalidInput(
              Where(source, lines.line_number(), field_begin - begin + 1) + ": column " +
              Quote(role < kChannelCount ? kChannelNames[role] : Describe(Role(role))) + ": " +
              Quote(text::Trim(std::string_view(field_begin, field_end - field_begin))) +
              " is not a finite number");
        }
        target[role]->push_back(value);
        p = after;
      } else {
        while (p != end && !is_separator(*p)) ++p;
      }
      ++fields;
      if constexpr (!kBlanks) {
        if (p == end) break;
        ++p;  // the delimiter
      }
    }
    if (fields <= last_needed) {
      return Status::InvalidInput(
          Where(source, lines.line_number()) + ": row has " + std::to_string(fields) +
          " fields but the columns need " + std::to_string(last_needed + 1) +
          " (a truncated row?)");
    }
    // A last line without its newline may have been cut anywhere, even inside a
    // number that did parse: it must have every column.
    if (!lines.terminated()) {
      const std::size_t all = SplitFields(line, kDelimiter).size();
      if (all < column_count) {
        return Status::InvalidInput(Where(source, lines.line_number()) + ": the last row has " +
                                    std::to_string(all) + " fields but the column-name line has " +
                                    std::to_string(column_count) + " (a truncated row?)");
      }
    }
    if (estimate.Count(line.size() + 1)) {
      for (std::vector<double>* column : target) {
        if (column != nullptr) text::ReserveColumn(column, estimate.rows());
      }
    }
  }
  return Status::Ok();
}

XsensTextReader::XsensTextReader(const std::string& source, const InputUnits& units,
                                 ReadColumns columns, std::size_t size_hint)
    : state_(std::make_unique<State>(size_hint)) {
  state_->rec.source = source;
  state_->units = units;
  state_->columns = columns;
}

XsensTextReader::XsensTextReader(XsensTextReader&&) noexcept = default;
XsensTextReader::~XsensTextReader() = default;

Status XsensTextReader::Add(std::string_view piece) {
  State& s = *state_;
  return s.pieces.Add(piece, [&s](text::LineCursor& lines) { return s.ReadLines(lines); });
}

Result<Recording> XsensTextReader::Finish() {
  State& s = *state_;
  if (Status read = s.pieces.Finish([&s](text::LineCursor& lines) { return s.ReadLines(lines); });
      !read.ok()) {
    return read;
  }
  Recording& rec = s.rec;
  const std::string& source = rec.source;
  if (s.column_line == 0) {
    return Status::InvalidInput(source + ": no column-name line and no data (the file is " +
                                (s.pieces.started() ? "only header lines" : "empty") + ")");
  }
  if (rec.size() + s.taken == 0) {
    return Status::InvalidInput(Where(source, s.column_line) +
                                ": no data rows after the column-name line");
  }
  if (s.ticks) {
    TicksToSeconds(&s.tick_values);
    rec.time_s = std::move(s.tick_values);
  }
  // A time column with gaps gives no sample times (MT Manager writes NaN into
  // SampleTimeFine for some devices); the header's update rate still may.
  const auto missing = [](const std::vector<double>& v) {
    return static_cast<std::size_t>(std::count_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }));
  };
  rec.time_missing = missing(rec.time_s);
  if (rec.time_missing > 0) rec.time_s.clear();
  for (int c = 0; c < kChannelCount; ++c) rec.missing[c] = missing(rec.channels[c]);
  s.ToSI(rec);
  return std::move(rec);
}

Recording XsensTextReader::TakeRows() {
  State& s = *state_;
  Recording taken;
  s.taken += s.rec.size();
  for (int c = 0; c < kChannelCount; ++c) taken.channels[c].swap(s.rec.channels[c]);
  taken.temperature_c.swap(s.rec.temperature_c);
  s.ToSI(taken);
  return taken;
}

Result<Recording> ReadXsensText(std::string_view file_text, const std::string& source,
                                const InputUnits& units, ReadColumns columns) {
  XsensTextReader reader(source, units, columns, file_text.size());
  if (Status s = reader.Add(file_text); !s.ok()) return s;
  return reader.Finish();
}

}  // namespace imucal
