// The strict reader of HTTP/1.1 request heads (RFC 9112 §2, §3, §5, §6; RFC 9110
// §5, §10.1.1). Every byte a client sends passes it before any request is served:
// it admits only what the RFCs allow and this server needs, so that cpp-httplib,
// whose own head reading is lenient (../shared/notes/cpp-httplib-0.11.md), is only
// handed heads that it reads exactly as this does. What it refuses, it refuses
// with a Status whose code http/problem.cc turns into the HTTP status.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"

namespace imucal {

struct HeadLimits {
  // A request line or a field line, its CRLF included: cpp-httplib's own limit
  // (CPPHTTPLIB_HEADER_MAX_LENGTH, CPPHTTPLIB_REQUEST_URI_MAX_LENGTH: 8192).
  std::size_t max_line_bytes = 8192;
  std::size_t max_head_bytes = 64u << 10;  // the whole head, its empty line included
  std::size_t max_fields = 100;
};

struct HeaderField {
  std::string_view name;   // compare case-insensitively
  std::string_view value;  // without the whitespace around it
};

// A head that passed. The views point into the bytes that were read.
struct RequestHead {
  std::size_t begin = 0;     // where the request line starts (after empty lines, RFC 9112 §2.2)
  std::size_t size = 0;      // where the head ends, its empty line included
  std::string_view method;   // GET, HEAD, POST, PUT, DELETE, OPTIONS, PATCH, TRACE or CONNECT
  std::string_view target;   // origin-form: an absolute path and an optional "?query"
  std::string_view path;     // the target before '?', percent-encoded as sent
  std::string_view query;    // after '?'; empty without one
  int minor_version = 1;     // HTTP/1.<minor_version>: 0 or 1
  std::vector<HeaderField> fields;
  std::uint64_t content_length = 0;  // 0 without a Content-Length
  bool close = false;                // "Connection: close", or HTTP/1.0 without keep-alive
  bool expect_continue = false;      // "Expect: 100-continue"

  // The first field called `name` (case-insensitive), or nullopt.
  std::optional<std::string_view> Field(std::string_view name) const;
};

struct HeadParse {
  enum Outcome { kIncomplete, kComplete, kRefused };
  Outcome outcome = kIncomplete;
  // When kComplete; when kRefused, what was read before the refusal: the method
  // and target once the request line was valid (else empty), the fields before
  // the one at fault.
  RequestHead head;
  // When kRefused: what is wrong, and where. kMalformed (the syntax: a bare LF or
  // CR, obs-fold, whitespace before a colon, a bad target, a missing or second
  // Host, a Content-Length that is not one number), kNotImplemented (an unknown
  // method), kVersionNotSupported, kTargetTooLong, kHeadTooLarge, kLengthRequired
  // (Transfer-Encoding), kExpectationFailed (an Expect other than 100-continue).
  Status refusal;
};

// Reads the head at the start of `bytes`: kIncomplete while its end has not
// arrived and nothing so far is wrong or over a limit; kRefused at the first
// thing that is, even before the head is whole (a line ending in a bare LF is
// refused when that LF arrives).
HeadParse ParseRequestHead(std::string_view bytes, const HeadLimits& limits = {});

// Whether `s` is a token (RFC 9110 §5.6.2): one or more of tchar.
bool IsToken(std::string_view s);

// Equal ignoring ASCII case.
bool EqualsNoCase(std::string_view a, std::string_view b);

// The percent-decoding of a path or query component (RFC 3986 §2.1) that
// ParseRequestHead admitted; with plus_is_space, '+' is a space (a form's query).
std::string PercentDecode(std::string_view s, bool plus_is_space);

}  // namespace imucal
