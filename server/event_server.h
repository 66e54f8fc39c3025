// An httplib::Server whose open connections wait in one epoll set, not in a thread
// each. cpp-httplib 0.11.4 gives every connection a worker for as long as it stays
// open, so each request on a keep-alive connection costs a thread wake-up and a
// context switch, and idle connections hold workers. Here event threads (one per
// core) gather each request's head as it arrives; quick requests are answered on
// the event thread, in batches, the others by a worker. Either way the library's
// own request handling (parsing, routing, limits, error pages) answers them.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <vector>

#include <httplib.h>

namespace imucal {

struct EventServerOptions {
  // Requests processed at once by workers. An idle connection holds no worker; a
  // request holds one until it is answered (reading a slow upload included).
  int workers = 64;
  // Threads waiting on the epoll set; 0: one per core.
  int event_threads = 0;
  // Requests answered on an event thread: a GET without a body whose method and
  // path (no query) this accepts. They must be quick, since the other connections
  // of that thread wait meanwhile. Nothing is answered there when empty.
  std::function<bool(std::string_view method, std::string_view path)> quick = nullptr;
  // Called on an event thread before and after it answers the quick requests of
  // one wake (up to 64 connections). Every one of those requests was received
  // before begin_batch runs, so what it reads then is recent enough for all.
  std::function<void()> begin_batch = nullptr, end_batch = nullptr;
  // An idle keep-alive connection is closed after this long; so is one whose next
  // request's head has not arrived within it.
  std::chrono::seconds keep_alive_timeout{5};
  // Requests on one connection; the last is answered with "Connection: close".
  std::size_t keep_alive_max_requests = 1000;
  // A read or a write that waits longer than this ends the connection.
  std::chrono::seconds read_timeout{10};
  std::chrono::seconds write_timeout{10};
  // Past its first min_rate_grace, a request (its body, for a worker) must have
  // arrived at this average rate, or its connection ends: a client trickling a
  // body would otherwise hold a worker for as long as it likes.
  std::size_t min_request_bytes_per_s = 1024;
  std::chrono::seconds min_rate_grace{10};
};

class EventServer : public httplib::Server {
 public:
  explicit EventServer(EventServerOptions options);
  ~EventServer() override;

  // Serves the bound socket (bind_to_port / bind_to_any_port) until stop(); returns
  // once the requests in flight are answered and every connection is closed.
  // False when the server could not start (no epoll set, no bound socket).
  bool Serve();

  // Connections open now, and requests received that wait for a worker.
  std::size_t OpenConnections();
  std::size_t WaitingForWorker();

  struct Connection;  // a socket, its unread bytes and its state; in the .cc

 private:
  // The connections one event thread waits for, in its own epoll set: only that
  // thread takes their events, so none is ever taken twice or after its close.
  struct Shard {
    int epoll_fd = -1;
    std::mutex mutex;  // guards connections and each one's `busy`
    std::unordered_map<Connection*, std::unique_ptr<Connection>> connections;
  };

  // Called by the library's accept loop for each new connection: the socket joins
  // a shard instead of being served on the calling thread.
  bool process_and_close_socket(socket_t sock) override;

  void WaitForEvents(Shard& shard);  // an event thread
  void Work();                       // a worker: answers the requests handed to it
  // Answers or hands on the complete requests received on `c`.
  void Dispatch(Connection& c);
  // One request, its head in c's buffer; false when the connection must end.
  // Without may_wait (on an event thread), sends never wait (Connection::output).
  bool ServeOneRequest(Connection& c, bool may_wait);
  bool IsQuick(const Connection& c) const;
  void Return(Connection& c);  // back into its shard's epoll set
  void HandToWorker(Connection& c);
  void Close(Connection& c);
  // Those of the shard idle past keep_alive_timeout; on its event thread.
  void CloseIdleConnections(Shard& shard);
  static void CloseLocked(Shard& shard, Connection& c);  // shard.mutex held

  const EventServerOptions options_;
  int wake_fd_ = -1;  // an eventfd that, once written, wakes every event thread to stop
  std::atomic<bool> stopping_{false};
  std::vector<std::unique_ptr<Shard>> shards_;
  std::size_t next_shard_ = 0;  // the accept loop's round robin
  std::mutex work_mutex_;       // guards work_
  std::deque<Connection*> work_;  // connections with a request for a worker
  std::condition_variable work_ready_;
  std::vector<std::thread> event_threads_, workers_;
};

}  // namespace imucal
