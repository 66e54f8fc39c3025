// cpp-httplib's request processing over a RequestChannel.
#include "server/http_library.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string_view>
#include <type_traits>

#include "http/problem.h"

namespace imucal {
namespace {

// The versions whose process_request and Stream this adapter was read against
// (the notes in ../shared/notes/cpp-httplib-0.11.md; 0.18.7's httplib.h). Another
// version may parse, route or write differently: read its process_request and
// write_response_core, then add it here.
constexpr std::string_view kVersion = CPPHTTPLIB_VERSION;
static_assert(kVersion == "0.11.4" || kVersion == "0.18.7",
              "cpp-httplib version not checked against server/http_library.cc");

// The Stream interface this adapter implements, member by member.
static_assert(std::is_same_v<decltype(&httplib::Stream::is_readable),
                             bool (httplib::Stream::*)() const>);
static_assert(std::is_same_v<decltype(&httplib::Stream::is_writable),
                             bool (httplib::Stream::*)() const>);
static_assert(std::is_same_v<decltype(&httplib::Stream::read),
                             ssize_t (httplib::Stream::*)(char*, size_t)>);
static_assert(std::is_same_v<decltype(&httplib::Stream::get_remote_ip_and_port),
                             void (httplib::Stream::*)(std::string&, int&) const>);
static_assert(std::is_same_v<decltype(&httplib::Stream::get_local_ip_and_port),
                             void (httplib::Stream::*)(std::string&, int&) const>);
static_assert(std::is_same_v<decltype(&httplib::Stream::socket), socket_t (httplib::Stream::*)() const>);
constexpr auto kStreamWrite =
    static_cast<ssize_t (httplib::Stream::*)(const char*, size_t)>(&httplib::Stream::write);

bool StartsWithNoCase(std::string_view line, std::string_view prefix) {
  return line.size() >= prefix.size() && EqualsNoCase(line.substr(0, prefix.size()), prefix);
}

}  // namespace

// The library's server with its protected request processing reachable. 0.11
// takes the stream alone; 0.18 also the peer's and the local address.
class HttpLibrary::Server final : public httplib::Server {
 public:
  bool Process(httplib::Stream& strm, RequestChannel& channel,
               const std::function<void(httplib::Request&)>& setup) {
    bool connection_closed = false;  // the library's view; the channel decides
    // Only the branch that compiles against the installed version is instantiated.
    const auto process = [&](auto& self) {
      if constexpr (requires { self.process_request(strm, false, connection_closed, setup); }) {
        return self.process_request(strm, false, connection_closed, setup);
      } else {
        return self.process_request(strm, channel.remote_ip(), channel.remote_port(),
                                    channel.local_ip(), channel.local_port(), false,
                                    connection_closed, setup);
      }
    };
    return process(*this);
  }

  using Setup = const std::function<void(httplib::Request&)>&;
  static_assert(
      std::is_same_v<decltype(&Server::process_request),
                     bool (httplib::Server::*)(httplib::Stream&, bool, bool&, Setup)> ||
          std::is_same_v<decltype(&Server::process_request),
                         bool (httplib::Server::*)(httplib::Stream&, const std::string&, int,
                                                   const std::string&, int, bool, bool&, Setup)>,
      "cpp-httplib's Server::process_request is neither 0.11's nor 0.18's");
};

// What the library reads and writes. Reads are the channel's. The head of each
// response is gathered whole and has its connection fields replaced; the rest
// passes through.
class HttpLibrary::Stream final : public httplib::Stream {
 public:
  Stream(RequestChannel& channel, std::string keep_alive)
      : channel_(channel), keep_alive_(std::move(keep_alive)) {}

  // The channel's reads wait (and time out) themselves.
  bool is_readable() const override { return true; }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    if (head_read_ < request_head_.size()) {
      const std::size_t n = std::min(size, request_head_.size() - head_read_);
      std::memcpy(ptr, request_head_.data() + head_read_, n);
      head_read_ += n;
      return static_cast<ssize_t>(n);
    }
    return channel_.Read(ptr, size);
  }

  // A request head the library reads in place of the one sent, which the caller
  // has taken off the channel.
  void ReplaceRequestHead(std::string head) { request_head_ = std::move(head); }

  using httplib::Stream::write;
  ssize_t write(const char* ptr, size_t size) override {
    if (in_body_) return channel_.Write(ptr, size);
    head_.append(ptr, size);
    const std::size_t end = head_.find("\r\n\r\n");
    if (end == std::string::npos) return static_cast<ssize_t>(size);
    std::string rest = head_.substr(end + 4);
    std::string head = Rewritten(std::string_view(head_).substr(0, end + 2));
    head_.clear();
    if (channel_.Write(head.data(), head.size()) < 0) return -1;
    if (!rest.empty() && channel_.Write(rest.data(), rest.size()) < 0) return -1;
    return static_cast<ssize_t>(size);
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = channel_.remote_ip();
    port = channel_.remote_port();
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = channel_.local_ip();
    port = channel_.local_port();
  }
  // Not the connection's descriptor: 0.11.4's process_request answers 500 to any
  // whose number is FD_SETSIZE (1024) or more (Debian's build has no
  // CPPHTTPLIB_USE_POLL), and nothing else used here needs one.
  socket_t socket() const override { return INVALID_SOCKET; }

 private:
  // A response head (status line and fields, each line with its CRLF) as sent:
  // an interim 1xx unchanged; a final one with the channel's Connection or
  // Keep-Alive field, and no Content-Length on a 204 or 304 (RFC 9110 §8.6).
  std::string Rewritten(std::string_view head) {
    // "HTTP/1.1 NNN ..."
    const int status = head.size() > 12 ? std::atoi(std::string(head.substr(9, 3)).c_str()) : 0;
    if (status < kHttpOk) return std::string(head) + "\r\n";  // 100 Continue
    in_body_ = true;
    const bool no_length = status == kHttpNoContent || status == kHttpNotModified;
    std::string out;
    for (std::size_t pos = 0; pos < head.size();) {
      const std::size_t eol = head.find("\r\n", pos) + 2;
      const std::string_view line = head.substr(pos, eol - pos);
      pos = eol;
      if (StartsWithNoCase(line, "Connection:") || StartsWithNoCase(line, "Keep-Alive:") ||
          (no_length && StartsWithNoCase(line, "Content-Length:"))) {
        continue;
      }
      out += line;
    }
    out += channel_.EndsAfterResponse() ? "Connection: close\r\n" : keep_alive_;
    return out + "\r\n";
  }

  RequestChannel& channel_;
  const std::string keep_alive_;
  std::string head_;  // of the response being written, until it is whole
  std::string request_head_;
  std::size_t head_read_ = 0;
  bool in_body_ = false;
};

HttpLibrary::HttpLibrary(int keep_alive_timeout_s, std::size_t keep_alive_max_requests)
    : server_(std::make_unique<Server>()),
      keep_alive_timeout_s_(keep_alive_timeout_s),
      keep_alive_max_requests_(keep_alive_max_requests) {
  (void)kStreamWrite;
}

HttpLibrary::~HttpLibrary() = default;

httplib::Server& HttpLibrary::server() { return *server_; }

bool HttpLibrary::Serve(RequestChannel& channel, const RequestHead& head) {
  Stream strm(channel, "Keep-Alive: timeout=" + std::to_string(keep_alive_timeout_s_) +
                           ", max=" + std::to_string(keep_alive_max_requests_) + "\r\n");
  // Range and If-Range ask for partial content, which the API has none of; the
  // library would parse a Range before the setup below could drop it, and answer
  // one it cannot parse with 400. It reads the head without them.
  const auto partial = [](const HeaderField& f) {
    return EqualsNoCase(f.name, "Range") || EqualsNoCase(f.name, "If-Range");
  };
  if (std::any_of(head.fields.begin(), head.fields.end(), partial)) {
    std::string rebuilt = std::string(head.method) + " " + std::string(head.target) + " HTTP/1." +
                          std::to_string(head.minor_version) + "\r\n";
    for (const HeaderField& f : head.fields) {
      if (!partial(f)) rebuilt += std::string(f.name) + ": " + std::string(f.value) + "\r\n";
    }
    rebuilt += "\r\n";
    char sent[4096];  // the head as sent, all of it already received
    for (std::size_t left = head.size - head.begin; left > 0;) {
      const ssize_t n = channel.Read(sent, std::min(left, sizeof sent));
      if (n <= 0) return false;
      left -= static_cast<std::size_t>(n);
    }
    strm.ReplaceRequestHead(std::move(rebuilt));
  }
  const auto setup = [&head](httplib::Request& req) {
    // The fields as sent: the library percent-decodes values, which would make it
    // read a field otherwise than the head's reader did.
    req.headers.clear();
    for (const HeaderField& f : head.fields) {
      // The library answers "br" with brotli at quality 11, about half a second per
      // 300 KB of JSON (what every browser's fleet list would wait for); gzip takes
      // milliseconds and shrinks it as well. Only gzip is offered to the library.
      if (EqualsNoCase(f.name, "Accept-Encoding")) {
        if (f.value.find("gzip") != std::string_view::npos) req.headers.emplace(f.name, "gzip");
        continue;
      }
      req.headers.emplace(f.name, f.value);
    }
    // The library compares Expect case-sensitively.
    if (head.expect_continue) req.headers.erase("Expect"), req.headers.emplace("Expect", "100-continue");
    req.ranges.clear();  // served whole: the API has no partial content
  };
  return server_->Process(strm, channel, setup);
}

}  // namespace imucal
