// A client TCP connection to a loopback port that sends and reads raw bytes, for
// tests that must control exactly what goes on the wire; and a free loopback port.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace imucal::testing {

// A loopback port nothing listens on now (the kernel's choice, released at once),
// for a server that must be given its port.
inline int UnusedPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof a;
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size);
  ::close(fd);
  return ntohs(a.sin_port);
}

class RawConnection {
 public:
  explicit RawConnection(int port) : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
    if (fd_ >= 0 && ::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
    const timeval timeout{2, 0};  // no send may block a test for longer
    if (fd_ >= 0) ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  }
  ~RawConnection() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return fd_ >= 0; }

  // Sends all of `bytes`; false when the server stopped taking them (it may close
  // before reading everything).
  bool Send(std::string_view bytes) {
    while (!bytes.empty()) {
      const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (n <= 0) return false;
      bytes.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }

  // Reads until `done` holds for everything read so far, the server closes the
  // connection (closed() is then true), or `timeout` passes.
  std::string Read(std::chrono::milliseconds timeout,
                   const std::function<bool(const std::string&)>& done) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!done(received_) && !closed_) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      pollfd p{fd_, POLLIN, 0};
      if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) {
        closed_ = true;
      } else {
        received_.append(buf, static_cast<std::size_t>(n));
      }
    }
    return received_;
  }

  // Reads until the server closes the connection or `timeout` passes.
  std::string ReadToClose(std::chrono::milliseconds timeout) {
    return Read(timeout, [](const std::string&) { return false; });
  }

  // Reads until `count` whole responses (head and Content-Length body) are in.
  std::string ReadResponses(int count, std::chrono::milliseconds timeout) {
    return Read(timeout, [count](const std::string& s) { return CompleteResponses(s) >= count; });
  }

  bool closed() const { return closed_; }

  // Status lines in `reply`: the responses begun.
  static int Responses(const std::string& reply) {
    int count = 0;
    for (std::size_t pos = 0; (pos = reply.find("HTTP/1.1 ", pos)) != std::string::npos; ++pos) {
      ++count;
    }
    return count;
  }

  // Responses in `reply` whose head and body (by its Content-Length) are whole.
  static int CompleteResponses(const std::string& reply) {
    int count = 0;
    for (std::size_t pos = 0;;) {
      const std::size_t head_end = reply.find("\r\n\r\n", pos);
      if (head_end == std::string::npos) return count;
      const std::size_t length_at = reply.find("Content-Length: ", pos);
      std::size_t length = 0;
      if (length_at != std::string::npos && length_at < head_end) {
        length = std::stoul(reply.substr(length_at + 16, head_end - length_at - 16));
      }
      pos = head_end + 4 + length;
      if (pos > reply.size()) return count;
      ++count;
    }
  }

 private:
  int fd_;
  std::string received_;
  bool closed_ = false;
};

// Sends `request` on a new connection; everything the server sends back until it
// closes the connection or `timeout` passes.
inline std::string Exchange(int port, const std::string& request,
                            std::chrono::milliseconds timeout = std::chrono::seconds(2)) {
  RawConnection c(port);
  if (!c.connected()) return "connect failed";
  c.Send(request);  // the server may close before taking everything: expected
  return c.ReadToClose(timeout);
}

}  // namespace imucal::testing
