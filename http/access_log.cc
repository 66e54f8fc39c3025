// Access log lines, formatted by hand: a JSON object built per request would cost
// more than the lookup it describes.
#include "http/access_log.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <random>

#include <nlohmann/json.hpp>

#include "domain/json_text.h"
#include "domain/rfc3339.h"
#include "http/keys.h"

namespace imucal {
namespace {

void Quoted(std::string& out, std::string_view v) {
  const bool plain = std::all_of(v.begin(), v.end(), [](char c) {
    return c >= 0x20 && c < 0x7f && c != '"' && c != '\\';
  });
  if (plain) {
    out += '"';
    out += v;
    out += '"';
  } else {
    out += Dump(nlohmann::json(std::string(v)));
  }
}

template <typename T, typename... Format>
void Number(std::string& out, T value, Format... format) {
  char digits[32];
  out.append(digits, std::to_chars(digits, digits + sizeof digits, value, format...).ptr);
}

// "2024-03-14T10:22:01.250Z": the whole seconds change once a second and are
// formatted then.
void Time(std::string& out, double now_unix_s) {
  thread_local long long t_second = -1;
  thread_local std::string t_prefix;
  const long long second = static_cast<long long>(std::floor(now_unix_s));
  if (second != t_second) {
    t_second = second;
    t_prefix = FormatRfc3339(static_cast<double>(second));
    t_prefix.pop_back();  // the 'Z'
  }
  const int ms = std::clamp(static_cast<int>((now_unix_s - static_cast<double>(second)) * 1e3), 0, 999);
  out += t_prefix;
  out += '.';
  out += static_cast<char>('0' + ms / 100);
  out += static_cast<char>('0' + ms / 10 % 10);
  out += static_cast<char>('0' + ms % 10);
  out += 'Z';
}

// '{"time":"...","level":"LEVEL"', a line's start.
void Begin(std::string& out, double now_unix_s, const char* level) {
  out += "{\"time\":\"";
  Time(out, now_unix_s);
  out += "\",\"level\":\"";
  out += level;
  out += '"';
}

// ',"NAME":"VALUE"', the value escaped.
void Text(std::string& out, const char* name, std::string_view value) {
  out += ",\"";
  out += name;
  out += "\":";
  Quoted(out, value);
}

bool IsPlainToken(std::string_view s) {
  return !s.empty() && s.size() <= 64 && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= '0' && c <= '9') || (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
           c == '.' || c == '_' || c == ':' || c == '-';
  });
}

// The query with the values of parameters that could carry a secret hidden.
std::string Redacted(std::string_view query) {
  std::string out;
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
    const std::size_t eq = pair.find('=');
    const std::string_view name = pair.substr(0, eq);
    const bool secret = name == "key" || name == "token" || name == "api_key" ||
                        name == "access_token" || name == "password" || name == "secret";
    if (!out.empty()) out += '&';
    out += (secret && eq != std::string_view::npos) ? std::string(name) + "=***" : std::string(pair);
  }
  return out;
}

// The id of the key in "Bearer imk_<id>_<secret>", or "".
std::string KeyIdOf(std::string_view authorization) {
  constexpr std::string_view kBearer = "Bearer ";
  if (authorization.substr(0, kBearer.size()) != kBearer) return {};
  const std::optional<KeyToken> token = ParseKeyToken(authorization.substr(kBearer.size()));
  return token ? token->key_id : std::string();
}

// 16 random hex digits, never all zeros (a W3C span id must not be).
std::string NewHexId() {
  thread_local std::mt19937_64 rng(std::random_device{}());
  std::uint64_t bits = 0;
  while (bits == 0) bits = rng();
  std::string id(16, '0');
  for (int i = 15; i >= 0; --i, bits >>= 4) id[i] = "0123456789abcdef"[bits & 15];
  return id;
}

bool IsLowerHex(std::string_view s) {
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

// W3C Trace Context §3.2: "VERSION-TRACE_ID-PARENT_ID-FLAGS", lowercase hex, the
// ids not all zeros, version ff invalid; a later version may add "-..." after.
bool IsTraceparent(std::string_view v) {
  if (v.size() < 55 || v[2] != '-' || v[35] != '-' || v[52] != '-') return false;
  const std::string_view version = v.substr(0, 2), trace = v.substr(3, 32),
                         parent = v.substr(36, 16), flags = v.substr(53, 2);
  if (!IsLowerHex(version) || version == "ff" || !IsLowerHex(trace) || !IsLowerHex(parent) ||
      !IsLowerHex(flags)) {
    return false;
  }
  if (trace == std::string(32, '0') || parent == std::string(16, '0')) return false;
  return version == "00" ? v.size() == 55 : (v.size() == 55 || v[55] == '-');
}

}  // namespace

std::string AccessLogLine(const AccessRecord& r, double now_unix_s) {
  const std::size_t q = r.target.find('?');
  const std::string query = q == std::string_view::npos ? "" : Redacted(r.target.substr(q + 1));
  std::string line;
  line.reserve(320 + r.target.size() + r.user_agent.size());
  Begin(line, now_unix_s, r.status >= 500 ? "error" : r.status >= 400 ? "warn" : "info");
  Text(line, "request_id", r.ids.request_id);
  Text(line, "remote", r.remote);
  Text(line, "method", r.method);
  Text(line, "path", r.target.substr(0, q));
  Text(line, "query", query);
  Text(line, "route", r.route);
  line += ",\"status\":";
  Number(line, r.status);
  line += ",\"duration_ms\":";
  Number(line, r.duration_s * 1e3, std::chars_format::fixed, 3);
  line += ",\"bytes_in\":";
  Number(line, r.bytes_in);
  line += ",\"bytes_out\":";
  Number(line, r.bytes_out);
  Text(line, "key_id", KeyIdOf(r.authorization));
  Text(line, "user_agent", r.user_agent.substr(0, 256));
  Text(line, "trace_id", r.ids.trace_id);
  Text(line, "parent_id", r.ids.parent_id);
  Text(line, "span_id", r.ids.span_id);
  line += '}';
  return line;
}

RequestIds RequestIds::Of(std::optional<std::string_view> request_id,
                          std::optional<std::string_view> traceparent) {
  RequestIds ids;
  ids.request_id = request_id && IsPlainToken(*request_id) ? std::string(*request_id) : NewHexId();
  if (traceparent && IsTraceparent(*traceparent)) {
    ids.trace_id = traceparent->substr(3, 32);
    ids.parent_id = traceparent->substr(36, 16);
    // Version 00 defines the sampled flag alone; a later version's others are
    // not echoed under 00.
    const int flags = std::stoi(std::string(traceparent->substr(53, 2)), nullptr, 16) & 0x01;
    ids.flags = flags ? "01" : "00";
    ids.span_id = NewHexId();
  }
  return ids;
}

std::string RequestIds::TraceResponse() const {
  return trace_id.empty() ? std::string() : "00-" + trace_id + "-" + span_id + "-" + flags;
}

std::string ServerErrorLine(const RequestIds& ids, int status, std::string_view cause,
                            double now_unix_s) {
  std::string line;
  Begin(line, now_unix_s, "error");
  Text(line, "message", status == 503 ? "unavailable" : "server error");
  Text(line, "request_id", ids.request_id);
  line += ",\"status\":";
  Number(line, status);
  Text(line, "cause", cause);
  Text(line, "trace_id", ids.trace_id);
  line += '}';
  return line;
}

}  // namespace imucal
