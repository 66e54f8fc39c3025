// The strict head reader, case by case (table-driven, as leveldb's filename tests):
// what it admits and how it reads it, and each thing RFC 9112 says to refuse.
#include "http/edge_status.h"
#include "http/http_head.h"

#include <string>

#include <gtest/gtest.h>

namespace imucal {
namespace {

TEST(HttpHeadTest, ReadsAWellFormedHead) {
  const std::string bytes =
      "POST /v1/devices/A1/runs?x=1 HTTP/1.1\r\nHost: imucal\r\nContent-Length: 12\r\n"
      "Authorization:   Bearer imk_a_b \t\r\nExpect: 100-Continue\r\n\r\nbody follows";
  const HeadParse p = ParseRequestHead(bytes);
  ASSERT_EQ(p.outcome, HeadParse::kComplete) << p.refusal.message();
  EXPECT_EQ(p.head.method, "POST");
  EXPECT_EQ(p.head.target, "/v1/devices/A1/runs?x=1");
  EXPECT_EQ(p.head.path, "/v1/devices/A1/runs");
  EXPECT_EQ(p.head.query, "x=1");
  EXPECT_EQ(p.head.minor_version, 1);
  EXPECT_EQ(p.head.content_length, 12u);
  EXPECT_TRUE(p.head.expect_continue);
  EXPECT_FALSE(p.head.close);
  EXPECT_EQ(p.head.Field("authorization"), "Bearer imk_a_b");
  EXPECT_EQ(p.head.Field("X-Missing"), std::nullopt);
  EXPECT_EQ(p.head.size, bytes.find("body follows"));
  EXPECT_EQ(p.head.begin, 0u);
}

TEST(HttpHeadTest, SkipsEmptyLinesBeforeTheRequestLine) {
  const HeadParse p = ParseRequestHead("\r\n\r\nGET / HTTP/1.1\r\nHost: x\r\n\r\n");
  ASSERT_EQ(p.outcome, HeadParse::kComplete) << p.refusal.message();
  EXPECT_EQ(p.head.begin, 4u);
  EXPECT_EQ(p.head.method, "GET");
}

TEST(HttpHeadTest, SaysWhenTheConnectionEnds) {
  struct Case {
    const char* head;
    bool close;
  } cases[] = {
      {"GET / HTTP/1.1\r\nHost: x\r\n\r\n", false},
      {"GET / HTTP/1.1\r\nHost: x\r\nConnection: Close\r\n\r\n", true},
      {"GET / HTTP/1.1\r\nHost: x\r\nConnection: keep-alive, close\r\n\r\n", true},
      {"GET / HTTP/1.0\r\n\r\n", true},
      {"GET / HTTP/1.0\r\nConnection: Keep-Alive\r\n\r\n", false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.head);
    const HeadParse p = ParseRequestHead(c.head);
    ASSERT_EQ(p.outcome, HeadParse::kComplete) << p.refusal.message();
    EXPECT_EQ(p.head.close, c.close);
  }
}

TEST(HttpHeadTest, WaitsForTheRestOfAnUnfinishedHead) {
  for (const char* partial : {"", "GE", "GET / HTTP/1.1", "GET / HTTP/1.1\r", "GET / HTTP/1.1\r\n",
                              "GET / HTTP/1.1\r\nHost: x\r\n", "GET / HTTP/1.1\r\nHost: x\r\n\r"}) {
    SCOPED_TRACE(partial);
    EXPECT_EQ(ParseRequestHead(partial).outcome, HeadParse::kIncomplete);
  }
}

TEST(HttpHeadTest, RefusesWhatRfc9112SaysToRefuse) {
  const std::string line(9000, 'a');
  std::string many = "GET / HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 100; ++i) many += "X-" + std::to_string(i) + ": v\r\n";
  struct Case {
    const char* name;
    std::string bytes;
    StatusCode code;
    const char* detail;
  } cases[] = {
      // Framing: each of these made cpp-httplib 0.11.4 read a hidden request.
      {"an unknown method", "FOO / HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\n",
       edge::kNotImplemented, "method 'FOO' is not one this server knows"},
      {"a method that is not a token", "G(T / HTTP/1.1\r\nHost: x\r\n\r\n", StatusCode::kMalformed,
       "is not a token"},
      {"two Content-Lengths", "POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\nContent-Length: 40\r\n\r\n",
       StatusCode::kMalformed, "Content-Length is given more than once"},
      {"a Content-Length list", "POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 0, 40\r\n\r\n",
       StatusCode::kMalformed, "Content-Length '0, 40' is not one number"},
      {"a percent-encoded Content-Length", "POST / HTTP/1.1\r\nHost: x\r\nContent-Length: %30\r\n\r\n",
       StatusCode::kMalformed, "Content-Length '%30' is not one number"},
      {"a signed Content-Length", "POST / HTTP/1.1\r\nHost: x\r\nContent-Length: +5\r\n\r\n",
       StatusCode::kMalformed, "is not one number"},
      {"an empty Content-Length", "POST / HTTP/1.1\r\nHost: x\r\nContent-Length:\r\n\r\n",
       StatusCode::kMalformed, "is not one number"},
      {"chunked", "POST / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n",
       edge::kLengthRequired, "Transfer-Encoding (chunked) is not accepted"},
      {"chunked and a length",
       "POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 3\r\nTransfer-Encoding: chunked\r\n\r\n",
       edge::kLengthRequired, "Transfer-Encoding"},
      {"a head ending in a bare LF", "GET / HTTP/1.1\r\nHost: x\n\n", StatusCode::kMalformed,
       "header line 1 ends in a bare LF"},
      {"a request line ending in a bare LF", "GET / HTTP/1.1\nHost: x\r\n\r\n",
       StatusCode::kMalformed, "the request line ends in a bare LF"},
      // Refused when the LF arrives, before the head ends.
      {"LF-terminated lines, unfinished", "GET / HTTP/1.1\r\nHost: x\r\nX-A: 1\nX-B: 2\n",
       StatusCode::kMalformed, "header line 2 ends in a bare LF"},
      {"an empty line of a bare LF first", "\nGET / HTTP/1.1\r\nHost: x\r\n\r\n",
       StatusCode::kMalformed, "bare LF"},
      {"a bare CR", "GET / HTTP/1.1\r\nHost: x\rX-Y: z\r\n\r\n", StatusCode::kMalformed,
       "a bare CR"},
      {"obs-fold", "GET / HTTP/1.1\r\nHost: x\r\nX-A: 1\r\n  continued\r\n\r\n",
       StatusCode::kMalformed, "header line 3 starts with whitespace"},
      {"whitespace before the colon", "GET / HTTP/1.1\r\nHost : x\r\n\r\n", StatusCode::kMalformed,
       "no whitespace before the ':'"},
      {"a field without a colon", "GET / HTTP/1.1\r\nHost: x\r\nnonsense\r\n\r\n",
       StatusCode::kMalformed, "header line 2 'nonsense' has no ':'"},
      {"a NUL in a value", std::string("GET / HTTP/1.1\r\nHost: x\r\nX-A: a\0b\r\n\r\n", 37),
       StatusCode::kMalformed, "the control character '\\x00' at column 7"},
      {"no Host", "GET / HTTP/1.1\r\nAccept: */*\r\n\r\n", StatusCode::kMalformed,
       "has no Host header field"},
      {"two Hosts", "GET / HTTP/1.1\r\nHost: a\r\nHost: b\r\n\r\n", StatusCode::kMalformed,
       "Host is given more than once"},
      {"two Authorizations", "GET / HTTP/1.1\r\nHost: a\r\nAuthorization: a\r\nAuthorization: b\r\n\r\n",
       StatusCode::kMalformed, "Authorization is given more than once"},
      {"two spaces", "GET  / HTTP/1.1\r\nHost: x\r\n\r\n", StatusCode::kMalformed,
       "with one space between each"},
      {"no version", "GET /\r\nHost: x\r\n\r\n", StatusCode::kMalformed, "one space between each"},
      {"HTTP/2.0", "GET / HTTP/2.0\r\nHost: x\r\n\r\n", edge::kVersionNotSupported,
       "HTTP/2.0 is not supported"},
      {"a lower-case version", "GET / http/1.1\r\nHost: x\r\n\r\n", StatusCode::kMalformed,
       "is not HTTP/1.1 or HTTP/1.0"},
      {"absolute form", "GET http://x/ HTTP/1.1\r\nHost: x\r\n\r\n", StatusCode::kMalformed,
       "is not a path"},
      {"asterisk form", "OPTIONS * HTTP/1.1\r\nHost: x\r\n\r\n", StatusCode::kMalformed,
       "is not a path"},
      {"a fragment", "GET /a#b HTTP/1.1\r\nHost: x\r\n\r\n", StatusCode::kMalformed,
       "'#' at column 3"},
      {"a raw non-ASCII byte", "GET /\xc3\xa9 HTTP/1.1\r\nHost: x\r\n\r\n", StatusCode::kMalformed,
       "at column 2"},
      {"a broken percent-encoding", "GET /a%2 HTTP/1.1\r\nHost: x\r\n\r\n", StatusCode::kMalformed,
       "does not start a percent-encoding"},
      {"a %u escape", "GET /%u0041 HTTP/1.1\r\nHost: x\r\n\r\n", StatusCode::kMalformed,
       "does not start a percent-encoding"},
      {"a bad Connection", "GET / HTTP/1.1\r\nHost: x\r\nConnection: keep alive\r\n\r\n",
       StatusCode::kMalformed, "is not a list of tokens"},
      {"another expectation", "POST / HTTP/1.1\r\nHost: x\r\nExpect: 200-ok\r\n\r\n",
       edge::kExpectationFailed, "only 100-continue is"},
      // Limits.
      {"a long request line", "GET /" + line + " HTTP/1.1\r\n", edge::kTargetTooLong,
       "longer than 8192 bytes"},
      {"a long request line, unfinished", "GET /" + line, edge::kTargetTooLong,
       "longer than 8192 bytes"},
      {"a long header line", "GET / HTTP/1.1\r\nX-A: " + line, edge::kHeadTooLarge,
       "header line 1 is longer than 8192 bytes"},
      {"too many fields", many + "\r\n", edge::kHeadTooLarge, "more than 100 header fields"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const HeadParse p = ParseRequestHead(c.bytes);
    ASSERT_EQ(p.outcome, HeadParse::kRefused);
    EXPECT_EQ(p.refusal.code(), c.code) << p.refusal.message();
    EXPECT_NE(p.refusal.message().find(c.detail), std::string::npos) << p.refusal.message();
  }
}

TEST(HttpHeadTest, RefusesAHeadOverItsSizeLimitBeforeItEnds) {
  std::string head = "GET / HTTP/1.1\r\nHost: x\r\n";
  while (head.size() < 70000) head += "X-Field: " + std::string(1000, 'v') + "\r\n";
  const HeadParse p = ParseRequestHead(head, HeadLimits{.max_fields = 1000});
  ASSERT_EQ(p.outcome, HeadParse::kRefused);
  EXPECT_EQ(p.refusal.code(), edge::kHeadTooLarge);
  EXPECT_NE(p.refusal.message().find("larger than 65536 bytes"), std::string::npos);
}

TEST(HttpHeadTest, PercentDecodesAsRfc3986Says) {
  EXPECT_EQ(PercentDecode("/v1/devices/A%2FB", false), "/v1/devices/A/B");
  EXPECT_EQ(PercentDecode("a+b%20c", false), "a+b c");
  EXPECT_EQ(PercentDecode("a+b%20c", true), "a b c");
  EXPECT_EQ(PercentDecode("%e2%82%ac", false), "\xe2\x82\xac");
}

TEST(HttpHeadTest, TokensAndCaseInsensitiveNames) {
  EXPECT_TRUE(IsToken("Content-Length"));
  EXPECT_TRUE(IsToken("x!#$%&'*+-.^_`|~9"));
  EXPECT_FALSE(IsToken(""));
  EXPECT_FALSE(IsToken("a b"));
  EXPECT_FALSE(IsToken("a:b"));
  EXPECT_TRUE(EqualsNoCase("Content-LENGTH", "content-length"));
  EXPECT_FALSE(EqualsNoCase("a[", "A{"));  // '[' | 0x20 is '{': only letters fold
}

}  // namespace
}  // namespace imucal
