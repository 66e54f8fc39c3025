// RFC 3339 parsing and formatting on <chrono>'s civil calendar (no time-zone state).
#include "domain/rfc3339.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/messages.h"

namespace imucal {
namespace {

bool Digits(std::string_view s, std::size_t pos, std::size_t count, int* out) {
  if (pos + count > s.size()) return false;
  int v = 0;
  for (std::size_t i = pos; i < pos + count; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    v = v * 10 + (s[i] - '0');
  }
  *out = v;
  return true;
}

}  // namespace

Result<double> ParseRfc3339(std::string_view s) {
  const auto bad = [&](const char* what) {
    return Status::InvalidInput(text::Quote(s) + " is not an RFC 3339 time (" + what +
                                "; expected e.g. 2024-03-14T10:22:01Z)");
  };
  int year, month, day, hour, minute, second;
  if (!Digits(s, 0, 4, &year) || s.size() < 10 || s[4] != '-' || !Digits(s, 5, 2, &month) ||
      s[7] != '-' || !Digits(s, 8, 2, &day)) {
    return bad("the date must be YYYY-MM-DD");
  }
  if (s.size() < 19) return bad("the time must be hh:mm:ss");
  if (s[10] != 'T' && s[10] != 't' && s[10] != ' ') return bad("date and time need a 'T'");
  if (!Digits(s, 11, 2, &hour) || s[13] != ':' || !Digits(s, 14, 2, &minute) || s[16] != ':' ||
      !Digits(s, 17, 2, &second)) {
    return bad("the time must be hh:mm:ss");
  }
  const std::chrono::year_month_day date{std::chrono::year(year),
                                         std::chrono::month(static_cast<unsigned>(month)),
                                         std::chrono::day(static_cast<unsigned>(day))};
  if (!date.ok()) return bad("no such date");
  if (hour > 23 || minute > 59 || second > 60) return bad("no such time of day");
  std::size_t pos = 19;
  double fraction = 0;
  if (pos < s.size() && s[pos] == '.') {
    double scale = 0.1;
    ++pos;
    const std::size_t start = pos;
    while (pos < s.size() && s[pos] >= '0' && s[pos] <= '9') {
      fraction += (s[pos] - '0') * scale;
      scale /= 10;
      ++pos;
    }
    if (pos == start) return bad("a '.' needs digits after it");
  }
  int offset_s = 0;
  if (pos < s.size() && (s[pos] == 'Z' || s[pos] == 'z')) {
    ++pos;
  } else if (pos < s.size() && (s[pos] == '+' || s[pos] == '-')) {
    int oh, om;
    if (!Digits(s, pos + 1, 2, &oh) || pos + 3 >= s.size() || s[pos + 3] != ':' ||
        !Digits(s, pos + 4, 2, &om) || oh > 23 || om > 59) {
      return bad("the offset must be +hh:mm or -hh:mm");
    }
    offset_s = (s[pos] == '+' ? 1 : -1) * (oh * 3600 + om * 60);
    pos += 6;
  } else {
    return bad("a time zone is required: Z or +hh:mm");
  }
  if (pos != s.size()) return bad("unexpected text after the time zone");
  const double days =
      static_cast<double>(std::chrono::sys_days(date).time_since_epoch().count());
  return days * 86400 + hour * 3600 + minute * 60 + second + fraction - offset_s;
}

std::string FormatRfc3339(double unix_s, int fraction_digits) {
  using namespace std::chrono;
  // RFC 3339 has four-digit years: 0000-01-01T00:00:00Z to 9999-12-31T23:59:59Z.
  unix_s = std::clamp(unix_s, -62167219200.0, 253402300799.0);
  const double scale = fraction_digits == 3 ? 1e3 : 1;
  const long long ticks = static_cast<long long>(std::floor(unix_s * scale));
  const long long whole = ticks >= 0 ? ticks / static_cast<long long>(scale)
                                     : -((-ticks + static_cast<long long>(scale) - 1) /
                                         static_cast<long long>(scale));
  const sys_seconds t{seconds(whole)};
  const sys_days day = floor<days>(t);
  const year_month_day date{day};
  const hh_mm_ss<seconds> time{t - day};
  char buf[64];  // room for any int the compiler cannot see is a four-digit year
  const int n = std::snprintf(buf, sizeof buf, "%04d-%02u-%02uT%02d:%02d:%02d", int(date.year()),
                              unsigned(date.month()), unsigned(date.day()),
                              int(time.hours().count()), int(time.minutes().count()),
                              int(time.seconds().count()));
  if (fraction_digits == 3) {
    std::snprintf(buf + n, sizeof buf - n, ".%03lldZ", ticks - whole * 1000);
  } else {
    std::snprintf(buf + n, sizeof buf - n, "Z");
  }
  return buf;
}

double NowUnixSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace imucal
