// The request head reader: lines, the request line, field lines, then the fields
// that frame the message.
#include "http/http_head.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <string>

#include "http/edge_status.h"

namespace imucal {
namespace {

constexpr std::array<std::string_view, 9> kMethods = {"GET",     "HEAD",  "POST",
                                                      "PUT",     "DELETE", "OPTIONS",
                                                      "PATCH",   "TRACE", "CONNECT"};

bool IsTchar(unsigned char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
         std::string_view("!#$%&'*+-.^_`|~").find(static_cast<char>(c)) != std::string_view::npos;
}

bool IsHex(char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
}

int HexValue(char c) {
  return c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10;
}

// A field value's octets (RFC 9110 §5.5): visible ASCII, obs-text, SP and HTAB.
bool IsFieldValueOctet(unsigned char c) { return c == '\t' || (c >= 0x20 && c != 0x7f); }

// What an origin-form target may hold (RFC 3986 pchar, '/', '?'); '%' is checked
// to start a percent-encoding.
bool IsTargetOctet(unsigned char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
         std::string_view("-._~!$&'()*+,;=:@/?%").find(static_cast<char>(c)) !=
             std::string_view::npos;
}

std::string Printable(std::string_view s) {
  std::string out = "'";
  for (const char c : s.substr(0, 64)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  return out + (s.size() > 64 ? "...'" : "'");
}

Status Refuse(StatusCode code, std::string detail) { return Status::Of(code, std::move(detail)); }

Status Malformed(std::string detail) { return Refuse(StatusCode::kMalformed, std::move(detail)); }

std::optional<Status> CheckTarget(std::string_view target) {
  if (target.empty() || target[0] != '/') {
    return Malformed("the request target " + Printable(target) +
                     " is not a path: send the origin form, such as /v1/devices");
  }
  for (std::size_t i = 0; i < target.size(); ++i) {
    const auto c = static_cast<unsigned char>(target[i]);
    if (!IsTargetOctet(c)) {
      return Malformed("the request target has " + Printable(target.substr(i, 1)) +
                       " at column " + std::to_string(i + 1) +
                       ", which a URI does not allow unencoded (RFC 3986)");
    }
    if (c == '%' && (i + 2 >= target.size() || !IsHex(target[i + 1]) || !IsHex(target[i + 2]))) {
      return Malformed("the request target has a '%' at column " + std::to_string(i + 1) +
                       " that does not start a percent-encoding (%XX)");
    }
  }
  return std::nullopt;
}

std::optional<Status> ReadRequestLine(std::string_view line, RequestHead& head) {
  const std::size_t first = line.find(' ');
  const std::size_t last = line.rfind(' ');
  if (first == std::string_view::npos || first == last ||
      line.find(' ', first + 1) != last) {
    return Malformed("the request line " + Printable(line) +
                     " is not 'METHOD TARGET HTTP/1.1' with one space between each");
  }
  const std::string_view method = line.substr(0, first);
  const std::string_view target = line.substr(first + 1, last - first - 1);
  const std::string_view version = line.substr(last + 1);
  if (!IsToken(method)) {
    return Malformed("the request line's method " + Printable(method) + " is not a token");
  }
  if (std::find(kMethods.begin(), kMethods.end(), method) == kMethods.end()) {
    return Refuse(edge::kNotImplemented,
                  "method " + Printable(method) + " is not one this server knows");
  }
  if (version == "HTTP/1.1" || version == "HTTP/1.0") {
    head.minor_version = version.back() - '0';
  } else if (version.size() == 8 && version.starts_with("HTTP/") &&
             std::isdigit(static_cast<unsigned char>(version[5])) && version[6] == '.' &&
             std::isdigit(static_cast<unsigned char>(version[7]))) {
    return Refuse(edge::kVersionNotSupported,
                  std::string(version) + " is not supported: send HTTP/1.1");
  } else {
    return Malformed("the request line's version " + Printable(version) +
                     " is not HTTP/1.1 or HTTP/1.0");
  }
  if (std::optional<Status> bad = CheckTarget(target)) return bad;
  head.method = method;
  head.target = target;
  const std::size_t q = target.find('?');
  head.path = target.substr(0, q);
  head.query = q == std::string_view::npos ? std::string_view() : target.substr(q + 1);
  return std::nullopt;
}

std::optional<Status> ReadFieldLine(std::string_view line, std::size_t number,
                                    RequestHead& head) {
  const std::string where = "header line " + std::to_string(number);
  if (line[0] == ' ' || line[0] == '\t') {
    return Malformed(where + " starts with whitespace (a folded line, which RFC 9112 §5.2 "
                     "no longer allows)");
  }
  const std::size_t colon = line.find(':');
  if (colon == std::string_view::npos) return Malformed(where + " " + Printable(line) + " has no ':'");
  const std::string_view name = line.substr(0, colon);
  if (!IsToken(name)) {
    return Malformed(where + ": the field name " + Printable(name) +
                     " is not a token (no whitespace before the ':', RFC 9112 §5.1)");
  }
  std::string_view value = line.substr(colon + 1);
  for (std::size_t i = 0; i < value.size(); ++i) {
    if (!IsFieldValueOctet(static_cast<unsigned char>(value[i]))) {
      return Malformed(where + " (" + std::string(name) + ") has the control character " +
                       Printable(value.substr(i, 1)) + " at column " +
                       std::to_string(colon + 2 + i));
    }
  }
  const std::size_t b = value.find_first_not_of(" \t");
  value = b == std::string_view::npos ? std::string_view()
                                      : value.substr(b, value.find_last_not_of(" \t") - b + 1);
  head.fields.push_back({name, value});
  return std::nullopt;
}

// The fields that frame the message and say how to answer it.
std::optional<Status> ReadFraming(RequestHead& head) {
  const auto count = [&](std::string_view name) {
    return std::count_if(head.fields.begin(), head.fields.end(),
                         [&](const HeaderField& f) { return EqualsNoCase(f.name, name); });
  };
  for (const std::string_view once : {"Host", "Content-Length", "Authorization", "Content-Type"}) {
    if (count(once) > 1) {
      return Malformed("the header field " + std::string(once) + " is given more than once");
    }
  }
  if (head.minor_version == 1 && count("Host") == 0) {
    return Malformed("the request has no Host header field, which RFC 9112 §3.2 requires of HTTP/1.1");
  }
  if (count("Transfer-Encoding") > 0) {
    return Refuse(edge::kLengthRequired,
                  "send the body with a Content-Length; Transfer-Encoding (chunked) is not "
                  "accepted");
  }
  if (const std::optional<std::string_view> length = head.Field("Content-Length")) {
    if (length->empty() || length->size() > 18 ||
        length->find_first_not_of("0123456789") != std::string_view::npos) {
      return Malformed("Content-Length " + Printable(*length) +
                       " is not one number of bytes (RFC 9110 §8.6)");
    }
    head.content_length = std::stoull(std::string(*length));
  }
  bool keep_alive = false;
  for (const HeaderField& f : head.fields) {
    if (EqualsNoCase(f.name, "Connection")) {
      for (std::size_t pos = 0; pos <= f.value.size();) {
        const std::size_t comma = std::min(f.value.find(',', pos), f.value.size());
        std::string_view option = f.value.substr(pos, comma - pos);
        const std::size_t b = option.find_first_not_of(" \t");
        option = b == std::string_view::npos
                     ? std::string_view()
                     : option.substr(b, option.find_last_not_of(" \t") - b + 1);
        if (!option.empty() && !IsToken(option)) {
          return Malformed("Connection " + Printable(f.value) + " is not a list of tokens");
        }
        head.close = head.close || EqualsNoCase(option, "close");
        keep_alive = keep_alive || EqualsNoCase(option, "keep-alive");
        pos = comma + 1;
      }
    } else if (EqualsNoCase(f.name, "Expect")) {
      if (!EqualsNoCase(f.value, "100-continue")) {
        return Refuse(edge::kExpectationFailed,
                      "Expect " + Printable(f.value) + " cannot be met: only 100-continue is");
      }
      head.expect_continue = true;
    }
  }
  if (head.minor_version == 0 && !keep_alive) head.close = true;
  return std::nullopt;
}

}  // namespace

bool IsToken(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return IsTchar(static_cast<unsigned char>(c));
  });
}

bool EqualsNoCase(std::string_view a, std::string_view b) {
  const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c | 0x20) : c; };
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [&](char x, char y) {
           return lower(x) == lower(y);
         });
}

std::optional<std::string_view> RequestHead::Field(std::string_view name) const {
  for (const HeaderField& f : fields) {
    if (EqualsNoCase(f.name, name)) return f.value;
  }
  return std::nullopt;
}

std::string PercentDecode(std::string_view s, bool plus_is_space) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && IsHex(s[i + 1]) && IsHex(s[i + 2])) {
      out += static_cast<char>(HexValue(s[i + 1]) * 16 + HexValue(s[i + 2]));
      i += 2;
    } else {
      out += plus_is_space && s[i] == '+' ? ' ' : s[i];
    }
  }
  return out;
}

HeadParse ParseRequestHead(std::string_view bytes, const HeadLimits& limits) {
  HeadParse result;
  const auto refuse = [&](Status s) {
    result.outcome = HeadParse::kRefused;
    result.refusal = std::move(s);
    return result;
  };
  RequestHead& head = result.head;
  std::size_t pos = 0;
  std::size_t line_number = 0;  // 0: the request line still to come
  for (;;) {
    const std::size_t lf = bytes.find('\n', pos);
    const std::size_t end = lf == std::string_view::npos ? bytes.size() : lf;
    // A CR anywhere but before the LF (RFC 9112 §2.2: a bare CR is refused).
    const std::size_t cr = bytes.substr(pos, end - pos).find('\r');
    if (cr != std::string_view::npos && pos + cr + 1 != end) {
      return refuse(Malformed((line_number == 0 ? std::string("the request line")
                                                : "header line " + std::to_string(line_number)) +
                              " has a CR that does not end it (a bare CR)"));
    }
    if (lf != std::string_view::npos && (lf == pos || bytes[lf - 1] != '\r')) {
      return refuse(Malformed((line_number == 0 ? std::string("the request line")
                                                : "header line " + std::to_string(line_number)) +
                              " ends in a bare LF: lines end in CRLF (RFC 9112 §2.2)"));
    }
    const std::size_t line_bytes = end - pos + (lf == std::string_view::npos ? 0 : 1);
    if (line_bytes > limits.max_line_bytes) {
      return refuse(line_number == 0
                        ? Refuse(edge::kTargetTooLong,
                                 "the request line is longer than " +
                                     std::to_string(limits.max_line_bytes) + " bytes")
                        : Refuse(edge::kHeadTooLarge,
                                 "header line " + std::to_string(line_number) +
                                     " is longer than " + std::to_string(limits.max_line_bytes) +
                                     " bytes"));
    }
    if (end > limits.max_head_bytes) {
      return refuse(Refuse(edge::kHeadTooLarge,
                           "the request head is larger than " +
                               std::to_string(limits.max_head_bytes) + " bytes"));
    }
    if (lf == std::string_view::npos) return result;  // kIncomplete
    const std::string_view line = bytes.substr(pos, lf - 1 - pos);
    pos = lf + 1;
    if (line_number == 0) {
      if (line.empty()) {  // an empty line before the request line is ignored
        head.begin = pos;
        continue;
      }
      if (std::optional<Status> bad = ReadRequestLine(line, head)) return refuse(std::move(*bad));
      line_number = 1;
      continue;
    }
    if (line.empty()) break;
    if (head.fields.size() == limits.max_fields) {
      return refuse(Refuse(edge::kHeadTooLarge,
                           "the request has more than " + std::to_string(limits.max_fields) +
                               " header fields"));
    }
    if (std::optional<Status> bad = ReadFieldLine(line, line_number, head)) {
      return refuse(std::move(*bad));
    }
    ++line_number;
  }
  head.size = pos;
  if (std::optional<Status> bad = ReadFraming(head)) return refuse(std::move(*bad));
  result.outcome = HeadParse::kComplete;
  return result;
}

}  // namespace imucal
