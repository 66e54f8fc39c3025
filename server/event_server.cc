// The epoll-driven connection handling of EventServer.
#include "server/event_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <string>

namespace imucal {

struct EventServer::Connection {
  int fd = -1;
  Shard* shard = nullptr;  // the one whose event thread waits for it
  std::string remote_ip, local_ip;
  int remote_port = -1, local_port = -1;
  std::vector<char> input = std::vector<char>(16 << 10);  // received, [begin, end) unread
  std::size_t input_begin = 0, input_end = 0;
  std::size_t requests = 0;  // answered
  // What an event thread could not send without waiting; a worker sends it, then,
  // if close_after_output, lingers (Linger) and ends the connection.
  std::string output;
  bool close_after_output = false;
  bool busy = false;  // taken by a thread: in no epoll wait, never closed for idleness
  std::chrono::steady_clock::time_point idle_since;  // the last answer, or the accept

  std::string_view Unread() const {
    return {input.data() + input_begin, input_end - input_begin};
  }
};

namespace {

// Quick requests answered on an event thread per wake of one connection (pipelined
// ones); the rest wait for the next wake, so one client cannot hold the thread.
constexpr int kQuickPerWake = 8;

// Where the head of the request at the start of `bytes` ends (after its empty
// line, CRLF or bare LF as the library accepts), or npos while it is incomplete.
std::size_t HeadEnd(std::string_view bytes) {
  const std::size_t crlf = bytes.find("\n\r\n");
  const std::size_t lf = bytes.find("\n\n");
  return std::min(crlf == std::string_view::npos ? crlf : crlf + 3,
                  lf == std::string_view::npos ? lf : lf + 2);
}

bool StartsWithNoCase(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() &&
         std::equal(prefix.begin(), prefix.end(), s.begin(), [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) == b;
         });
}

// Whether a request head announces a body.
bool HasBody(std::string_view head) {
  for (std::size_t pos = head.find('\n'); pos != std::string_view::npos;
       pos = head.find('\n', pos + 1)) {
    const std::string_view line = head.substr(pos + 1);
    if (StartsWithNoCase(line, "content-length:") || StartsWithNoCase(line, "transfer-encoding:")) {
      return true;
    }
  }
  return false;
}

// Blocking sends end at the socket's SO_SNDTIMEO.
bool SendAll(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t k = ::send(fd, p, n, MSG_NOSIGNAL);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    p += k;
    n -= static_cast<std::size_t>(k);
  }
  return true;
}

// After a response that ends the connection: the write side is shut, so that the
// client sees the end, and what it still sends (a refused body) is read and dropped
// until it pauses for 100 ms, at most 16 MB or 2 s. Closing with unread bytes would
// reset the connection, and the client could lose the response.
void Linger(int fd) {
  ::shutdown(fd, SHUT_WR);
  constexpr std::size_t kMaxBytes = 16u << 20;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  char buffer[1 << 16];
  for (std::size_t drained = 0;
       drained < kMaxBytes && std::chrono::steady_clock::now() < deadline;) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) return;
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, MSG_DONTWAIT);
    if (n <= 0) return;
    drained += static_cast<std::size_t>(n);
  }
}

// Whether bytes have arrived that nothing has read yet.
bool HasUnread(const EventServer::Connection& c) {
  char byte;
  return c.input_begin < c.input_end || ::recv(c.fd, &byte, 1, MSG_PEEK | MSG_DONTWAIT) > 0;
}

void SetTimeout(int fd, int option, std::chrono::seconds timeout) {
  const timeval tv{static_cast<time_t>(timeout.count()), 0};
  ::setsockopt(fd, SOL_SOCKET, option, &tv, sizeof tv);
}

void Address(const sockaddr_storage& a, std::string& ip, int& port) {
  char host[INET6_ADDRSTRLEN] = {};
  if (a.ss_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
    ::inet_ntop(AF_INET, &v4->sin_addr, host, sizeof host);
    port = ntohs(v4->sin_port);
  } else if (a.ss_family == AF_INET6) {
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
    ::inet_ntop(AF_INET6, &v6->sin6_addr, host, sizeof host);
    port = ntohs(v6->sin6_port);
  }
  ip = host;
}

// Reads what has arrived without waiting; false when the peer closed or failed.
bool Receive(EventServer::Connection& c) {
  if (c.input_begin > 0) {
    std::memmove(c.input.data(), c.input.data() + c.input_begin, c.input_end - c.input_begin);
    c.input_end -= c.input_begin;
    c.input_begin = 0;
  }
  if (c.input_end == c.input.size()) return true;  // full: the library reads the rest
  const ssize_t n =
      ::recv(c.fd, c.input.data() + c.input_end, c.input.size() - c.input_end, MSG_DONTWAIT);
  if (n > 0) {
    c.input_end += static_cast<std::size_t>(n);
    return true;
  }
  return n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR);
}

// The library's view of one request on a connection: reads come from the
// connection's unread bytes, then from the socket; writes are gathered so that a
// response's head and a small body leave in one send. On an event thread
// (may_wait false) a send never waits: what the socket does not take at once is
// kept in the connection's output for a worker.
class ConnectionStream final : public httplib::Stream {
 public:
  ConnectionStream(EventServer::Connection& c, const EventServerOptions& options, bool may_wait)
      : c_(c),
        may_wait_(may_wait),
        read_timeout_ms_(static_cast<int>(options.read_timeout.count() * 1000)),
        write_timeout_ms_(static_cast<int>(options.write_timeout.count() * 1000)),
        min_bytes_per_s_(static_cast<double>(options.min_request_bytes_per_s)),
        grace_(options.min_rate_grace) {}

  // Both cpp-httplib 0.11's interface and later ones (wait_readable, wait_writable,
  // duration) are provided; no `override`, so that each version finds its own.
  bool is_readable() const {
    return c_.input_begin < c_.input_end || Wait(POLLIN, read_timeout_ms_);
  }
  bool wait_readable() const { return is_readable(); }
  bool is_writable() const { return Wait(POLLOUT, write_timeout_ms_); }
  bool wait_writable() const { return is_writable(); }
  time_t duration() const { return 0; }

  // Blocking reads past the buffered bytes end at the socket's SO_RCVTIMEO.
  ssize_t read(char* ptr, size_t size) {
    if (c_.input_begin == c_.input_end) {
      // Whatever is gathered goes first: a client may wait for "100 Continue".
      if (!Flush() || TooSlow()) return Fail(-1);
      ssize_t n;
      do {
        n = ::recv(c_.fd, c_.input.data(), c_.input.size(), 0);
      } while (n < 0 && errno == EINTR);
      if (n <= 0) return Fail(n == 0 ? 0 : -1);  // the peer closed; an error or a timeout
      c_.input_begin = 0;
      c_.input_end = static_cast<std::size_t>(n);
    }
    const std::size_t k = std::min(size, c_.input_end - c_.input_begin);
    std::memcpy(ptr, c_.input.data() + c_.input_begin, k);
    c_.input_begin += k;
    bytes_read_ += k;
    return static_cast<ssize_t>(k);
  }

  using httplib::Stream::write;
  ssize_t write(const char* ptr, size_t size) {
    const std::string_view bytes(ptr, size);
    // The library writes a response's status line and headers in one piece.
    if (!head_written_ && bytes.starts_with("HTTP/1.") && bytes.size() > 9 && bytes[9] != '1') {
      head_written_ = true;
      closes_ = bytes.find("\r\nConnection: close\r\n") != std::string_view::npos;
    }
    if (out_.size() + size > kGatherBytes) {
      if (!Flush()) return -1;
      if (size > kGatherBytes) return Send(ptr, size) ? static_cast<ssize_t>(size) : -1;
    }
    out_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const {
    ip = c_.remote_ip;
    port = c_.remote_port;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const {
    ip = c_.local_ip;
    port = c_.local_port;
  }
  socket_t socket() const { return c_.fd; }

  bool Flush() {
    const bool sent = Send(out_.data(), out_.size());
    out_.clear();
    return sent;
  }
  // The response said "Connection: close" (a refused request whose body was never
  // read, say), or a read failed (the rest of a body may be on its way, and must
  // never be read as a request): the connection ends once the response is sent.
  bool closes() const { return closes_ || read_failed_; }

 private:
  static constexpr std::size_t kGatherBytes = 64 << 10;

  ssize_t Fail(ssize_t result) {
    read_failed_ = true;
    return result;
  }

  // Past the grace period, the request has arrived slower than the minimum rate.
  bool TooSlow() const {
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start_;
    return elapsed > grace_ && static_cast<double>(bytes_read_) < min_bytes_per_s_ * elapsed.count();
  }

  bool Wait(short events, int timeout_ms) const {
    pollfd p{c_.fd, events, 0};
    int n;
    do {
      n = ::poll(&p, 1, timeout_ms);
    } while (n < 0 && errno == EINTR);
    return n > 0 && (p.revents & events) != 0;
  }

  bool Send(const char* p, std::size_t n) {
    if (may_wait_) return SendAll(c_.fd, p, n);
    while (n > 0 && c_.output.empty()) {
      const ssize_t k = ::send(c_.fd, p, n, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (k < 0 && errno == EINTR) continue;
      if (k < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
      if (k <= 0) return false;
      p += k;
      n -= static_cast<std::size_t>(k);
    }
    c_.output.append(p, n);
    return true;
  }

  EventServer::Connection& c_;
  const bool may_wait_;
  const int read_timeout_ms_, write_timeout_ms_;
  const double min_bytes_per_s_;
  const std::chrono::seconds grace_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::size_t bytes_read_ = 0;
  std::string out_;
  bool head_written_ = false;
  bool closes_ = false;
  bool read_failed_ = false;
};

}  // namespace

EventServer::EventServer(EventServerOptions options) : options_(std::move(options)) {
  // The library's accept loop hands each socket to this pool, which only adds it
  // to the epoll set.
  new_task_queue = [] { return new httplib::ThreadPool(1); };
  // What the library says in its Keep-Alive header.
  set_keep_alive_timeout(options_.keep_alive_timeout.count());
  set_keep_alive_max_count(options_.keep_alive_max_requests);
}

EventServer::~EventServer() = default;

bool EventServer::Serve() {
  const int event_threads = options_.event_threads > 0
                                ? options_.event_threads
                                : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  bool ready = wake_fd_ >= 0;
  for (int i = 0; ready && i < event_threads; ++i) {
    auto shard = std::make_unique<Shard>();
    shard->epoll_fd = ::epoll_create1(EPOLL_CLOEXEC);
    // Level-triggered: once written, every event thread's wait returns it.
    epoll_event wake{EPOLLIN, {.ptr = nullptr}};
    ready = shard->epoll_fd >= 0 &&
            ::epoll_ctl(shard->epoll_fd, EPOLL_CTL_ADD, wake_fd_, &wake) == 0;
    shards_.push_back(std::move(shard));
  }
  stopping_ = false;
  bool served = false;
  if (ready) {
    for (auto& shard : shards_) {
      event_threads_.emplace_back([this, s = shard.get()] { WaitForEvents(*s); });
    }
    for (int i = 0; i < std::max(1, options_.workers); ++i) workers_.emplace_back([this] { Work(); });
    served = listen_after_bind();  // returns after stop()
  }

  // Event threads first (they may still hand requests to workers), then the
  // workers, which answer every request handed to them before they end.
  stopping_ = true;
  if (wake_fd_ >= 0) {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);  // cannot overflow
  }
  for (std::thread& t : event_threads_) t.join();
  {
    std::lock_guard<std::mutex> lock(work_mutex_);  // no worker between its check and its wait
  }
  work_ready_.notify_all();
  for (std::thread& t : workers_) t.join();
  event_threads_.clear();
  workers_.clear();
  for (auto& shard : shards_) {
    std::lock_guard<std::mutex> lock(shard->mutex);
    while (!shard->connections.empty()) CloseLocked(*shard, *shard->connections.begin()->first);
    if (shard->epoll_fd >= 0) ::close(shard->epoll_fd);
  }
  shards_.clear();
  if (wake_fd_ >= 0) ::close(wake_fd_);
  return served;
}

std::size_t EventServer::OpenConnections() {
  std::size_t open = 0;
  for (auto& shard : shards_) {
    std::lock_guard<std::mutex> lock(shard->mutex);
    open += shard->connections.size();
  }
  return open;
}

std::size_t EventServer::WaitingForWorker() {
  std::lock_guard<std::mutex> lock(work_mutex_);
  return work_.size();
}

bool EventServer::process_and_close_socket(socket_t sock) {
  if (shards_.empty()) {  // listen_after_bind called without Serve: nothing to serve with
    ::close(sock);
    return false;
  }
  int yes = 1;
  ::setsockopt(sock, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);  // small responses, no delay
  SetTimeout(sock, SO_RCVTIMEO, options_.read_timeout);
  SetTimeout(sock, SO_SNDTIMEO, options_.write_timeout);
  auto owned = std::make_unique<Connection>();
  Connection& c = *owned;
  c.fd = sock;
  sockaddr_storage a{};
  socklen_t size = sizeof a;
  if (::getpeername(sock, reinterpret_cast<sockaddr*>(&a), &size) == 0) {
    Address(a, c.remote_ip, c.remote_port);
  }
  size = sizeof a;
  if (::getsockname(sock, reinterpret_cast<sockaddr*>(&a), &size) == 0) {
    Address(a, c.local_ip, c.local_port);
  }
  c.idle_since = std::chrono::steady_clock::now();

  Shard& shard = *shards_[next_shard_++ % shards_.size()];  // only the accept loop calls this
  c.shard = &shard;
  std::lock_guard<std::mutex> lock(shard.mutex);
  shard.connections.emplace(&c, std::move(owned));
  epoll_event ev{EPOLLIN | EPOLLONESHOT, {.ptr = &c}};
  if (::epoll_ctl(shard.epoll_fd, EPOLL_CTL_ADD, sock, &ev) != 0) {
    CloseLocked(shard, c);
    return false;
  }
  return true;
}

void EventServer::WaitForEvents(Shard& shard) {
  constexpr int kMaxEvents = 64;
  epoll_event events[kMaxEvents];
  Connection* ready[kMaxEvents];
  auto last_sweep = std::chrono::steady_clock::now();
  for (bool woken = false; !woken;) {
    const int n = ::epoll_wait(shard.epoll_fd, events, kMaxEvents, 1000);
    if (n < 0 && errno != EINTR) return;
    // Everything is received first, then answered: the batch's requests all
    // arrived before begin_batch.
    int count = 0;
    for (int i = 0; i < n; ++i) {
      auto* c = static_cast<Connection*>(events[i].data.ptr);
      if (c == nullptr) {
        woken = true;
        continue;
      }
      {
        std::lock_guard<std::mutex> lock(shard.mutex);
        c->busy = true;
      }
      if (Receive(*c)) {
        ready[count++] = c;
      } else {
        Close(*c);
      }
    }
    if (count > 0) {
      if (options_.begin_batch) options_.begin_batch();
      for (int i = 0; i < count; ++i) Dispatch(*ready[i]);
      if (options_.end_batch) options_.end_batch();
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - last_sweep >= std::chrono::seconds(1)) {
      CloseIdleConnections(shard);
      last_sweep = now;
    }
  }
}

void EventServer::Dispatch(Connection& c) {
  for (int answered = 0;; ++answered) {
    const std::string_view unread = c.Unread();
    const std::size_t head_end = HeadEnd(unread);
    if (head_end == std::string_view::npos) {
      // A head longer than the buffer: the library reads it, and refuses it or not.
      if (unread.size() == c.input.size()) return HandToWorker(c);
      return Return(c);  // the rest of the head is still to come
    }
    if (answered == kQuickPerWake || !IsQuick(c)) return HandToWorker(c);
    const bool keep = ServeOneRequest(c, /*may_wait=*/false);
    // A worker waits for a client slow to read, or lingers for one still sending.
    if (!c.output.empty() || (!keep && HasUnread(c))) {
      c.close_after_output = !keep;
      return HandToWorker(c);
    }
    if (!keep) return Close(c);
  }
}

bool EventServer::IsQuick(const Connection& c) const {
  const std::string_view head = c.Unread().substr(0, HeadEnd(c.Unread()));
  if (!options_.quick || !head.starts_with("GET ") || HasBody(head)) return false;
  const std::string_view target = head.substr(4, head.find_first_of(" \r\n", 4) - 4);
  return options_.quick("GET", target.substr(0, target.find('?')));
}

void EventServer::Work() {
  for (;;) {
    Connection* c = nullptr;
    {
      std::unique_lock<std::mutex> lock(work_mutex_);
      work_ready_.wait(lock, [this] { return stopping_ || !work_.empty(); });
      if (work_.empty()) return;
      c = work_.front();
      work_.pop_front();
    }
    // Handed either output to send and perhaps a connection to end, or a request
    // (its head whole, or longer than the buffer); then whatever whole requests follow.
    bool keep = true;
    if (!c->output.empty() || c->close_after_output) {
      keep = SendAll(c->fd, c->output.data(), c->output.size()) && !c->close_after_output;
      c->output.clear();
    } else {
      keep = ServeOneRequest(*c, /*may_wait=*/true);
    }
    while (keep && HeadEnd(c->Unread()) != std::string_view::npos && !stopping_) {
      keep = ServeOneRequest(*c, /*may_wait=*/true);
    }
    if (keep) {
      Return(*c);
    } else {
      Linger(c->fd);
      Close(*c);
    }
  }
}

bool EventServer::ServeOneRequest(Connection& c, bool may_wait) {
  ConnectionStream strm(c, options_, may_wait);
  const bool close_connection = c.requests + 1 >= options_.keep_alive_max_requests || stopping_;
  bool connection_closed = false;
  // cpp-httplib 0.11 takes the request's stream alone; later versions also take the
  // peer's and the local address. (A generic lambda: only the branch that compiles
  // against the installed version is instantiated.)
  const auto process = [&](auto& server) {
    if constexpr (requires {
                    server.process_request(strm, close_connection, connection_closed, nullptr);
                  }) {
      return server.process_request(strm, close_connection, connection_closed, nullptr);
    } else {
      return server.process_request(strm, c.remote_ip, c.remote_port, c.local_ip, c.local_port,
                                    close_connection, connection_closed, nullptr);
    }
  };
  const bool answered = process(*this);
  const bool sent = strm.Flush();
  ++c.requests;
  c.idle_since = std::chrono::steady_clock::now();
  return answered && sent && !connection_closed && !close_connection && !strm.closes();
}

void EventServer::Return(Connection& c) {
  if (stopping_) return Close(c);
  Shard& shard = *c.shard;
  std::lock_guard<std::mutex> lock(shard.mutex);
  c.busy = false;
  epoll_event ev{EPOLLIN | EPOLLONESHOT, {.ptr = &c}};
  if (::epoll_ctl(shard.epoll_fd, EPOLL_CTL_MOD, c.fd, &ev) != 0) CloseLocked(shard, c);
}

void EventServer::HandToWorker(Connection& c) {
  {
    std::lock_guard<std::mutex> lock(work_mutex_);
    work_.push_back(&c);
  }
  work_ready_.notify_one();
}

void EventServer::Close(Connection& c) {
  Shard& shard = *c.shard;
  std::lock_guard<std::mutex> lock(shard.mutex);
  CloseLocked(shard, c);
}

void EventServer::CloseLocked(Shard& shard, Connection& c) {
  ::epoll_ctl(shard.epoll_fd, EPOLL_CTL_DEL, c.fd, nullptr);
  ::shutdown(c.fd, SHUT_RDWR);
  ::close(c.fd);
  shard.connections.erase(&c);  // frees c
}

void EventServer::CloseIdleConnections(Shard& shard) {
  const auto limit = std::chrono::steady_clock::now() - options_.keep_alive_timeout;
  std::lock_guard<std::mutex> lock(shard.mutex);
  std::vector<Connection*> idle;
  for (const auto& [c, owned] : shard.connections) {
    if (!c->busy && c->idle_since < limit) idle.push_back(c);
  }
  for (Connection* c : idle) CloseLocked(shard, *c);
}

}  // namespace imucal
