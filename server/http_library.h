// The one place that touches cpp-httplib's internals: a subclass that reaches its
// protected request processing, the Stream it reads and writes through, and what
// is changed of what it sends. Everything else uses the library's public API
// (routes and hooks on server()). The signatures relied on are checked by
// static_assert in the .cc, so that an upgrade that changes them fails to build
// instead of changing behaviour. Built against 0.11.4 (Debian 12) and 0.18.7
// (Debian 13).
//
// The library is only ever handed requests whose head ParseRequestHead admitted,
// and it reads nothing past the request's body: the channel ends there.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <memory>
#include <string>

#include "http/http.h"
#include "http/http_head.h"

namespace imucal {

// One request's bytes as the library sees them: its head and then its body, from
// the connection's buffer and then the socket; reads end (0) at the body's end.
class RequestChannel {
 public:
  virtual ~RequestChannel() = default;
  // -1 when the peer closed, a read timed out or came too slowly, or the server stops.
  virtual ssize_t Read(char* data, std::size_t size) = 0;
  virtual ssize_t Write(const char* data, std::size_t size) = 0;
  // Whether the connection ends after the response now being written: the client
  // asked, it is the last request allowed, the server stops, or the request's body
  // has not been read to its end (whatever of it still comes is never a request).
  // Asked once, when the response's head is written; the answer is kept.
  virtual bool EndsAfterResponse() = 0;
  virtual const std::string& remote_ip() const = 0;
  virtual int remote_port() const = 0;
  virtual const std::string& local_ip() const = 0;
  virtual int local_port() const = 0;
  virtual int socket() const = 0;
};

class HttpLibrary {
 public:
  // What the response heads say of keep-alive (Keep-Alive: timeout=T, max=N).
  HttpLibrary(int keep_alive_timeout_s, std::size_t keep_alive_max_requests);
  ~HttpLibrary();

  // Where the API registers its routes and hooks.
  httplib::Server& server();

  // Serves the request at the start of `channel`, whose head is `head`. Header
  // values reach the handlers as sent (the library percent-decodes them), a
  // Range is ignored, and of the response the Connection and Keep-Alive fields
  // are the channel's (EndsAfterResponse); a 304 has no Content-Length. False
  // when no whole response could be written.
  bool Serve(RequestChannel& channel, const RequestHead& head);

 private:
  class Server;
  class Stream;
  std::unique_ptr<Server> server_;
  const int keep_alive_timeout_s_;
  const std::size_t keep_alive_max_requests_;
};

}  // namespace imucal
