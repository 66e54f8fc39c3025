// imucald's HTTP/1.1 connections. It listens on a socket of its own (SO_REUSEADDR
// only: a second server on a port in use fails to start instead of taking half of
// its connections). Open connections wait in epoll sets, one per event thread,
// and no event thread ever waits for a client. Every request's head is read whole
// and passes ParseRequestHead (http/http_head.h) before anything serves it, and no
// body is read past its Content-Length: what is a request, and where it ends, is
// decided here and only here. A request without a body that the application can
// answer from memory is answered on its event thread; the others by a worker,
// through cpp-httplib (server/http_library.h).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <vector>

#include "http/http_head.h"
#include "http/problem.h"
#include "server/http_library.h"

namespace imucal {

struct EventServerOptions {
  // Requests processed at once by workers. An idle connection holds no worker; a
  // request holds one until it is answered (reading its body included).
  int workers = 64;
  // Threads waiting on the epoll sets; 0: one per core.
  int event_threads = 0;
  // An idle keep-alive connection is closed after this long; so is one whose next
  // request's head has not arrived whole within it.
  std::chrono::seconds keep_alive_timeout{5};
  // Requests on one connection; the last is answered with "Connection: close".
  std::size_t keep_alive_max_requests = 1000;
  // A worker's wait for more of a body, or for the client to take a response.
  std::chrono::seconds read_timeout{10};
  std::chrono::seconds write_timeout{10};
  // Past its first min_rate_grace, a body must arrive at this average rate, or the
  // request fails (408): a trickled body would otherwise hold a worker.
  std::size_t min_request_bytes_per_s = 1024;
  std::chrono::seconds min_rate_grace{10};
  // A request declaring a larger body is refused (413) before any of it is read.
  std::uint64_t max_body_bytes = 64u << 20;
  HeadLimits head_limits = {};
  // Connections open at once. One past it is answered 503 with Retry-After and
  // closed as it is accepted. Each open connection buffers at most
  // head_limits.max_head_bytes + 1 unread bytes, and 16 KiB once it is idle: with
  // the defaults, 1024 × 64 KiB = 64 MiB of heads at most.
  std::size_t max_connections = 1024;
};

// What the server asks of the application, besides cpp-httplib's handling.
struct EventHandlers {
  using Clock = std::chrono::steady_clock;
  // The answer to `head` (no body) from memory alone, or nullopt.
  std::function<std::optional<Reply>(const RequestHead& head, std::string_view remote,
                                     Clock::time_point received)>
      from_memory;
  // The answer to a request refused on its head or its declared size; `head` when
  // the head was read whole.
  std::function<Reply(const Status& refusal, const RequestHead* head, std::string_view remote,
                      Clock::time_point received)>
      refuse;
  // Around the requests answered from memory in one wake of an event thread.
  std::function<void()> begin_batch, end_batch;
};

class EventServer {
 public:
  EventServer(EventServerOptions options, EventHandlers handlers, HttpLibrary& library);
  ~EventServer();

  // Binds `host:port` (port 0: any free one) and listens; the port. kUnavailable
  // when the address is in use, naming it.
  Result<int> Listen(const std::string& host, int port);

  // Serves the listening socket until Stop(); returns once the requests handed
  // to workers are answered and every connection is closed.
  void Serve();
  // From any thread: the listener closes, reads still waiting for a client end.
  void Stop();
  bool running() const { return running_; }

  // Connections open now, and requests received that wait for a worker.
  std::size_t OpenConnections() const { return open_connections_; }
  std::size_t WaitingForWorker();

  // Whether the request the calling worker serves failed to arrive in time (its
  // body stalled past read_timeout, or came slower than the minimum rate).
  static bool RequestTimedOut();

  // Whether Stop was called: a body still arriving is then cut short.
  bool Stopping() const { return stopping_; }

  struct Connection;  // a socket, its unread bytes and its state; in the .cc

 private:
  // The connections one event thread waits for, in its own epoll set: only that
  // thread takes their events, so none is taken twice or after its close.
  struct Shard {
    int epoll_fd = -1;
    std::mutex mutex;  // guards connections and each one's `busy`
    std::unordered_map<Connection*, std::unique_ptr<Connection>> connections;
  };
  class Channel;  // a RequestChannel over a connection, for a worker

  void Accept(int fd);
  void WaitForEvents(Shard& shard);  // an event thread
  void Work();                       // a worker
  // On an event thread: answers what can be answered from memory, hands the rest on.
  void Dispatch(Connection& c);
  // On a worker: the requests whose heads are in c's buffer, through the library.
  void ServeOnWorker(Connection& c);
  // Answers `head` (a request without a body) from memory when the application
  // can, and sends the answer: kNo (not answered), kContinue (the connection goes
  // on), kDone (it was handed to a worker, drained or closed).
  enum class Answered { kNo, kContinue, kDone };
  Answered FromMemory(Connection& c, const RequestHead& head,
                      std::chrono::steady_clock::time_point received, bool may_wait);
  // The refusal of a request; the connection then drains and ends.
  void Refuse(Connection& c, const Status& refusal, const RequestHead* head, bool may_wait);
  // Sends a whole response: without waiting on an event thread (what the socket
  // does not take stays in c.output for a worker), or waiting up to write_timeout.
  bool Send(Connection& c, std::string bytes, bool may_wait);
  // Shuts the write side and reads and drops what the client still sends until it
  // closes (at most 16 MB or 2 s) on an event thread: closing with unread bytes
  // would reset the connection, and the client could lose the response.
  void Drain(Connection& c);
  void Return(Connection& c);  // back into its shard's epoll set
  void HandToWorker(Connection& c);
  void Close(Connection& c);
  // Idle, unfinished and drained connections past their time; then, every 10 s,
  // the heap's free pages go back to the system (malloc_trim).
  void Sweep(Shard& shard);
  void CloseLocked(Shard& shard, Connection& c);  // shard.mutex held

  const EventServerOptions options_;
  const EventHandlers handlers_;
  HttpLibrary& library_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;  // an eventfd that, once written, wakes every waiting thread to stop
  std::atomic<bool> stopping_{false};
  std::atomic<bool> running_{false};
  std::vector<std::unique_ptr<Shard>> shards_;
  std::size_t next_shard_ = 0;  // the accept loop's round robin
  std::atomic<std::size_t> open_connections_{0};
  std::atomic<std::int64_t> last_trim_s_{0};  // steady clock, seconds
  std::mutex work_mutex_;       // guards work_
  std::deque<Connection*> work_;  // connections with a request for a worker
  std::condition_variable work_ready_;
  std::vector<std::thread> event_threads_, workers_;
};

}  // namespace imucal
