// The epoll-driven connections of EventServer, and the framing of each request.
#include "server/event_server.h"

#include <arpa/inet.h>
#include <malloc.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include "http/edge_status.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace imucal {

using Clock = std::chrono::steady_clock;

// After a connection's last answer, what the client still sends is read and
// dropped (a lingering close), so that it reads the answer rather than a reset:
// up to kDrainBytes for kDrainTime; after a body refused as too large (413), up
// to its declared length, at most kDrainRefusedBytes for kDrainRefusedTime, since
// most clients send a body whole before they read.
constexpr std::size_t kDrainBytes = 16u << 20;
constexpr std::chrono::seconds kDrainTime{2};
constexpr std::size_t kDrainRefusedBytes = std::size_t{1} << 30;
constexpr std::chrono::seconds kDrainRefusedTime{30};
// A connection's input buffer: it grows to the longest head allowed while one
// arrives, and shrinks back to this once everything in it is consumed.
constexpr std::size_t kInputBytes = 16u << 10;
// How often a sweep returns the heap's free pages to the system (malloc_trim).
constexpr std::chrono::seconds kTrimEvery{10};

struct EventServer::Connection {
  int fd = -1;
  Shard* shard = nullptr;  // the one whose event thread waits for it
  std::string remote_ip, local_ip;
  int remote_port = -1, local_port = -1;
  std::vector<char> input = std::vector<char>(kInputBytes);  // received; [begin, end) unread
  std::size_t input_begin = 0, input_end = 0;
  std::size_t requests = 0;  // answered
  // What an event thread could not send without waiting; a worker sends it, then
  // drains the connection if close_after_output.
  std::string output;
  bool close_after_output = false;
  bool busy = false;      // taken by a thread: in no epoll wait, never swept
  bool draining = false;  // answered for the last time; what still comes is dropped
  std::size_t drained = 0;
  // How much, and for how long, is read and dropped after the last answer.
  std::size_t drain_limit = kDrainBytes;
  Clock::duration drain_time = kDrainTime;
  Clock::time_point idle_since;  // the last answer, the accept, or the drain's start

  std::string_view Unread() const {
    return {input.data() + input_begin, input_end - input_begin};
  }
  void Consume(std::size_t n) {
    input_begin += n;
    if (input_begin != input_end) return;
    input_begin = input_end = 0;
    if (input.size() > kInputBytes) {
      input.resize(kInputBytes);
      input.shrink_to_fit();
    }
  }
};

namespace {

// Requests answered from memory per wake of one connection (pipelined ones); the
// rest wait for the next wake, so that one client cannot hold its event thread.
constexpr int kFromMemoryPerWake = 8;
// Writes gathered before a send, so that a response's head and a small body
// leave in one.
constexpr std::size_t kGatherBytes = 64u << 10;

thread_local bool t_timed_out = false;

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

// Waits until `fd` is ready for `events`, the server is woken to stop (wake_fd;
// -1: not waited for), or the timeout passes; true only in the first case.
bool WaitFor(int fd, short events, int wake_fd, std::chrono::milliseconds timeout) {
  pollfd p[2] = {{fd, events, 0}, {wake_fd, POLLIN, 0}};
  int n;
  do {
    n = ::poll(p, 2, static_cast<int>(timeout.count()));
  } while (n < 0 && errno == EINTR);
  return n > 0 && (p[1].revents & POLLIN) == 0 && (p[0].revents & (events | POLLHUP | POLLERR)) != 0;
}

// Sends everything, waiting for the socket up to `timeout` at a time (also while
// the server stops: a response in flight is finished).
bool SendAll(int fd, const char* p, std::size_t n, std::chrono::milliseconds timeout) {
  while (n > 0) {
    const ssize_t k = ::send(fd, p, n, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (k > 0) {
      p += k;
      n -= static_cast<std::size_t>(k);
    } else if (k < 0 && errno == EINTR) {
      continue;
    } else if (k < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      if (!WaitFor(fd, POLLOUT, -1, timeout)) return false;
    } else {
      return false;
    }
  }
  return true;
}

// Reads what has arrived without waiting, growing the buffer for a head up to
// `max_buffer`; false when the peer closed or failed.
bool Receive(EventServer::Connection& c, std::size_t max_buffer) {
  if (c.input_begin > 0) {
    std::memmove(c.input.data(), c.input.data() + c.input_begin, c.input_end - c.input_begin);
    c.input_end -= c.input_begin;
    c.input_begin = 0;
  }
  if (c.input_end == c.input.size()) {
    if (c.input.size() >= max_buffer) return true;  // the head reader refuses what is this long
    c.input.resize(std::min(max_buffer, 2 * c.input.size()));
  }
  const ssize_t n =
      ::recv(c.fd, c.input.data() + c.input_end, c.input.size() - c.input_end, MSG_DONTWAIT);
  if (n > 0) {
    c.input_end += static_cast<std::size_t>(n);
    return true;
  }
  return n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR);
}

// The wire form of a reply the server sends itself (from memory, or a refusal),
// with the same fields cpp-httplib's responses have.
std::string Serialize(const Reply& r, bool head_request, bool ends, const EventServerOptions& o) {
  std::string out;
  out.reserve(256 + r.body.size());
  out += "HTTP/1.1 ";
  out += std::to_string(r.status);
  out += ' ';
  out += StatusTitle(r.status);
  out += "\r\n";
  if (!r.content_type.empty()) {
    out += "Content-Type: ";
    out += r.content_type;
    out += "\r\n";
  }
  // No Content-Length on a 204 or 304 (RFC 9110 §8.6), and no body.
  const bool no_length = r.status == kHttpNoContent || r.status == kHttpNotModified;
  if (!no_length) {
    out += "Content-Length: ";
    out += std::to_string(r.body.size());
    out += "\r\n";
  }
  for (const auto& [name, value] : r.headers) {
    out += name;
    out += ": ";
    out += value;
    out += "\r\n";
  }
  out += ends ? "Connection: close\r\n"
              : "Keep-Alive: timeout=" + std::to_string(o.keep_alive_timeout.count()) +
                    ", max=" + std::to_string(o.keep_alive_max_requests) + "\r\n";
  out += "\r\n";
  if (!head_request && !no_length) out += r.body;
  return out;
}

Status TooLarge(std::uint64_t declared, std::uint64_t limit) {
  return Status::Of(edge::kTooLarge,
                    "the request body (Content-Length " + std::to_string(declared) +
                        ") is larger than the limit of " + std::to_string(limit >> 20) +
                        " MB (imucald --max-upload-mb)");
}

// What a refused head's log line can name: the head read up to the refusal, once
// its request line was valid.
const RequestHead* ReadSoFar(const HeadParse& p) { return p.head.method.empty() ? nullptr : &p.head; }

bool ReadsOnly(std::string_view method) { return method == "GET" || method == "HEAD"; }

}  // namespace

// A request's bytes for the library on a worker: the head and body from the
// connection's buffer, then from the socket, never past the body's end. Writes
// are gathered and sent waiting up to write_timeout.
class EventServer::Channel final : public RequestChannel {
 public:
  Channel(EventServer& server, Connection& c, const RequestHead& head)
      : server_(server),
        c_(c),
        left_(head.size - head.begin + head.content_length),
        close_requested_(head.close) {}

  ssize_t Read(char* data, std::size_t size) override {
    if (left_ == 0) return 0;
    if (c_.input_begin == c_.input_end && !Fill()) return -1;
    const std::size_t k = std::min({size, left_, c_.input_end - c_.input_begin});
    std::memcpy(data, c_.input.data() + c_.input_begin, k);
    c_.Consume(k);
    left_ -= k;
    read_ += k;
    return static_cast<ssize_t>(k);
  }

  ssize_t Write(const char* data, std::size_t size) override {
    if (out_.size() + size > kGatherBytes) {
      if (!Flush()) return -1;
      if (size > kGatherBytes) return SendNow(data, size) ? static_cast<ssize_t>(size) : -1;
    }
    out_.append(data, size);
    return static_cast<ssize_t>(size);
  }

  bool EndsAfterResponse() override {
    if (!ends_) {
      ends_ = close_requested_ || c_.requests + 1 >= server_.options_.keep_alive_max_requests ||
              server_.stopping_ || left_ > 0;
    }
    return *ends_;
  }

  const std::string& remote_ip() const override { return c_.remote_ip; }
  int remote_port() const override { return c_.remote_port; }
  const std::string& local_ip() const override { return c_.local_ip; }
  int local_port() const override { return c_.local_port; }
  int socket() const override { return c_.fd; }

  bool Flush() {
    const bool sent = SendNow(out_.data(), out_.size());
    out_.clear();
    return sent;
  }
  // Whether the connection must end after this request: the response said so,
  // or none was written.
  bool ends() const { return !ends_ || *ends_; }

 private:
  bool SendNow(const char* p, std::size_t n) {
    return SendAll(c_.fd, p, n,
                   std::chrono::duration_cast<std::chrono::milliseconds>(server_.options_.write_timeout));
  }

  // Waits for more of the request (the buffer is empty), within the read timeout
  // and the minimum rate; anything gathered goes first (a client may wait for
  // "100 Continue").
  bool Fill() {
    if (!Flush()) return false;
    const EventServerOptions& o = server_.options_;
    const std::chrono::duration<double> elapsed = Clock::now() - start_;
    if (elapsed > o.min_rate_grace &&
        static_cast<double>(read_) < static_cast<double>(o.min_request_bytes_per_s) * elapsed.count()) {
      t_timed_out = true;
      return false;
    }
    if (!WaitFor(c_.fd, POLLIN, server_.wake_fd_,
                 std::chrono::duration_cast<std::chrono::milliseconds>(o.read_timeout))) {
      t_timed_out = !server_.stopping_;
      return false;
    }
    ssize_t n;
    do {
      n = ::recv(c_.fd, c_.input.data(), c_.input.size(), MSG_DONTWAIT);
    } while (n < 0 && errno == EINTR);
    if (n <= 0) return false;
    c_.input_begin = 0;
    c_.input_end = static_cast<std::size_t>(n);
    return true;
  }

  EventServer& server_;
  Connection& c_;
  std::size_t left_;  // of the request's head and body, still to be read
  const bool close_requested_;
  std::optional<bool> ends_;
  const Clock::time_point start_ = Clock::now();
  std::size_t read_ = 0;
  std::string out_;
};

EventServer::EventServer(EventServerOptions options, EventHandlers handlers, HttpLibrary& library)
    : options_(std::move(options)),
      handlers_(std::move(handlers)),
      library_(library),
      wake_fd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {}

EventServer::~EventServer() {
  if (listen_fd_ >= 0) ::close(listen_fd_);
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

bool EventServer::RequestTimedOut() { return t_timed_out; }

Result<int> EventServer::Listen(const std::string& host, int port) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string where = host + ":" + std::to_string(port);
  if (const int rc = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
      rc != 0) {
    return Status::Unavailable("cannot listen on " + where + ": " + ::gai_strerror(rc));
  }
  const int fd = ::socket(found->ai_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
  int yes = 1;
  // SO_REUSEADDR lets a restarted server bind past connections in TIME_WAIT; it
  // never lets two listen on one port (SO_REUSEPORT would, and split the traffic).
  const bool bound = fd >= 0 && ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes) == 0 &&
                     ::bind(fd, found->ai_addr, found->ai_addrlen) == 0;
  const int error = errno;
  ::freeaddrinfo(found);
  if (!bound) {
    if (fd >= 0) ::close(fd);
    return Status::Unavailable("cannot listen on " + where + ": " +
                               (error == EADDRINUSE ? "address already in use (another imucald, or "
                                                      "another program, listens there)"
                                                    : std::strerror(error)));
  }
  sockaddr_storage a{};
  socklen_t size = sizeof a;
  if (::listen(fd, SOMAXCONN) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size) != 0) {
    ::close(fd);
    return Status::Unavailable("cannot listen on " + where + ": " + std::strerror(errno));
  }
  std::string ip;
  int chosen = 0;
  Address(a, ip, chosen);
  listen_fd_ = fd;
  return chosen;
}

void EventServer::Serve() {
  if (listen_fd_ < 0 || wake_fd_ < 0 || stopping_) return;
  const int event_threads = options_.event_threads > 0
                                ? options_.event_threads
                                : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  bool ready = true;
  for (int i = 0; ready && i < event_threads; ++i) {
    auto shard = std::make_unique<Shard>();
    shard->epoll_fd = ::epoll_create1(EPOLL_CLOEXEC);
    // Level-triggered: once written, every event thread's wait returns it.
    epoll_event wake{EPOLLIN, {.ptr = nullptr}};
    ready = shard->epoll_fd >= 0 && ::epoll_ctl(shard->epoll_fd, EPOLL_CTL_ADD, wake_fd_, &wake) == 0;
    shards_.push_back(std::move(shard));
  }
  if (ready) {
    for (auto& shard : shards_) event_threads_.emplace_back([this, s = shard.get()] { WaitForEvents(*s); });
    for (int i = 0; i < std::max(1, options_.workers); ++i) workers_.emplace_back([this] { Work(); });
    running_ = true;
    while (!stopping_) {
      if (!WaitFor(listen_fd_, POLLIN, wake_fd_, std::chrono::milliseconds(-1))) continue;
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd >= 0) {
        Accept(fd);
      } else if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));  // until a descriptor frees
      }
    }
  }
  ::close(listen_fd_);  // new clients are refused from here on
  listen_fd_ = -1;
  // Event threads first (they may still hand requests to workers), then the
  // workers, which answer every request handed to them before they end.
  Stop();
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
  running_ = false;
}

void EventServer::Stop() {
  stopping_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);  // cannot overflow
}

std::size_t EventServer::WaitingForWorker() {
  std::lock_guard<std::mutex> lock(work_mutex_);
  return work_.size();
}

void EventServer::Accept(int fd) {
  std::string remote_ip;
  int remote_port = -1;
  sockaddr_storage a{};
  socklen_t size = sizeof a;
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &size) == 0) Address(a, remote_ip, remote_port);
  if (open_connections_ >= options_.max_connections) {
    // Answered without waiting for the request: the send buffer of a new socket
    // takes a short reply whole. What the client sent already is read first, so
    // that the close does not reset the connection under the reply.
    const Reply reply = handlers_.refuse(
        Status::Unavailable("the server has " + std::to_string(options_.max_connections) +
                            " connections open, its limit; try again in a second"),
        nullptr, remote_ip, Clock::now());
    const std::string bytes = Serialize(reply, false, true, options_);
    char unread[4096];
    while (::recv(fd, unread, sizeof unread, MSG_DONTWAIT) > 0) {
    }
    [[maybe_unused]] const ssize_t sent =
        ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    ::shutdown(fd, SHUT_WR);
    ::close(fd);
    return;
  }
  auto owned = std::make_unique<Connection>();
  Connection& c = *owned;
  c.fd = fd;
  c.remote_ip = std::move(remote_ip);
  c.remote_port = remote_port;
  int yes = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof yes);  // small responses, no delay
  size = sizeof a;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &size) == 0) Address(a, c.local_ip, c.local_port);
  c.idle_since = Clock::now();
  Shard& shard = *shards_[next_shard_++ % shards_.size()];  // only the accept loop calls this
  c.shard = &shard;
  std::lock_guard<std::mutex> lock(shard.mutex);
  shard.connections.emplace(&c, std::move(owned));
  ++open_connections_;
  epoll_event ev{EPOLLIN | EPOLLONESHOT, {.ptr = &c}};
  if (::epoll_ctl(shard.epoll_fd, EPOLL_CTL_ADD, fd, &ev) != 0) CloseLocked(shard, c);
}

void EventServer::WaitForEvents(Shard& shard) {
  constexpr int kMaxEvents = 64;
  epoll_event events[kMaxEvents];
  Connection* ready[kMaxEvents];
  auto last_sweep = Clock::now();
  const std::size_t max_buffer = options_.head_limits.max_head_bytes + 1;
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
      if (c->draining) {
        Drain(*c);
      } else if (Receive(*c, max_buffer)) {
        ready[count++] = c;
      } else {
        Close(*c);
      }
    }
    if (count > 0) {
      if (handlers_.begin_batch) handlers_.begin_batch();
      for (int i = 0; i < count; ++i) Dispatch(*ready[i]);
      if (handlers_.end_batch) handlers_.end_batch();
    }
    const auto now = Clock::now();
    if (now - last_sweep >= std::chrono::seconds(1)) {
      Sweep(shard);
      last_sweep = now;
    }
  }
}

void EventServer::Dispatch(Connection& c) {
  for (int answered = 0;; ++answered) {
    const HeadParse p = ParseRequestHead(c.Unread(), options_.head_limits);
    if (p.outcome == HeadParse::kIncomplete) return Return(c);  // the rest is still to come
    const Clock::time_point received = Clock::now();
    if (p.outcome == HeadParse::kRefused) return Refuse(c, p.refusal, ReadSoFar(p), false);
    const RequestHead& head = p.head;
    if (head.content_length > options_.max_body_bytes) {
      return Refuse(c, TooLarge(head.content_length, options_.max_body_bytes), &head, false);
    }
    if (answered == kFromMemoryPerWake || head.content_length > 0 || !ReadsOnly(head.method)) {
      return HandToWorker(c);
    }
    const Answered answered_here = FromMemory(c, head, received, false);
    if (answered_here == Answered::kNo) return HandToWorker(c);
    if (answered_here == Answered::kDone) return;
  }
}

EventServer::Answered EventServer::FromMemory(Connection& c, const RequestHead& head,
                                              Clock::time_point received, bool may_wait) {
  const std::optional<Reply> reply = handlers_.from_memory(head, c.remote_ip, received);
  if (!reply) return Answered::kNo;
  const bool ends = head.close || c.requests + 1 >= options_.keep_alive_max_requests || stopping_;
  std::string bytes = Serialize(*reply, head.method == "HEAD", ends, options_);
  c.Consume(head.size);
  ++c.requests;
  c.idle_since = received;
  if (!Send(c, std::move(bytes), may_wait)) {
    Close(c);
    return Answered::kDone;
  }
  if (!c.output.empty()) {  // a client slow to read: a worker waits for it
    c.close_after_output = ends;
    HandToWorker(c);
    return Answered::kDone;
  }
  if (!ends) return Answered::kContinue;
  Drain(c);
  return Answered::kDone;
}

void EventServer::ServeOnWorker(Connection& c) {
  // The request handed over, and while the server runs, those pipelined after it.
  for (bool first = true; first || !stopping_; first = false) {
    const HeadParse p = ParseRequestHead(c.Unread(), options_.head_limits);
    if (p.outcome == HeadParse::kIncomplete) return Return(c);
    const Clock::time_point received = Clock::now();
    if (p.outcome == HeadParse::kRefused) return Refuse(c, p.refusal, ReadSoFar(p), true);
    const RequestHead& head = p.head;
    if (head.content_length > options_.max_body_bytes) {
      return Refuse(c, TooLarge(head.content_length, options_.max_body_bytes), &head, true);
    }
    if (head.content_length == 0 && ReadsOnly(head.method)) {
      // A batch of one: what may be answered from memory is, here too.
      if (handlers_.begin_batch) handlers_.begin_batch();
      const Answered answered = FromMemory(c, head, received, true);
      if (handlers_.end_batch) handlers_.end_batch();
      if (answered == Answered::kDone) return;
      if (answered == Answered::kContinue) continue;
    }
    c.Consume(head.begin);  // empty lines before the request line
    t_timed_out = false;
    Channel channel(*this, c, head);
    const bool answered = library_.Serve(channel, head);
    const bool sent = channel.Flush();
    ++c.requests;
    c.idle_since = received;
    if (!answered || !sent || channel.ends()) return Drain(c);
  }
  Close(c);
}

void EventServer::Refuse(Connection& c, const Status& refusal, const RequestHead* head,
                         bool may_wait) {
  const Reply reply = handlers_.refuse(refusal, head, c.remote_ip, Clock::now());
  c.input_begin = c.input_end = 0;  // nothing after a refused head is ever a request
  if (refusal.code() == edge::kTooLarge && head != nullptr) {
    c.drain_limit = std::min<std::size_t>(head->content_length, kDrainRefusedBytes);
    c.drain_time = kDrainRefusedTime;
  }
  if (!Send(c, Serialize(reply, false, true, options_), may_wait)) return Close(c);
  if (!c.output.empty()) {
    c.close_after_output = true;
    return HandToWorker(c);
  }
  Drain(c);
}

bool EventServer::Send(Connection& c, std::string bytes, bool may_wait) {
  if (may_wait) {
    const auto timeout = std::chrono::duration_cast<std::chrono::milliseconds>(options_.write_timeout);
    const bool sent = SendAll(c.fd, c.output.data(), c.output.size(), timeout) &&
                      SendAll(c.fd, bytes.data(), bytes.size(), timeout);
    c.output.clear();
    return sent;
  }
  std::size_t offset = 0;
  while (c.output.empty() && offset < bytes.size()) {
    const ssize_t k = ::send(c.fd, bytes.data() + offset, bytes.size() - offset,
                             MSG_NOSIGNAL | MSG_DONTWAIT);
    if (k > 0) {
      offset += static_cast<std::size_t>(k);
    } else if (k < 0 && errno == EINTR) {
      continue;
    } else if (k < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      break;
    } else {
      return false;
    }
  }
  c.output.append(bytes, offset);
  return true;
}

void EventServer::Drain(Connection& c) {
  if (!c.draining) {
    ::shutdown(c.fd, SHUT_WR);
    c.draining = true;
    c.drained = 0;
    c.idle_since = Clock::now();
  }
  char buffer[16u << 10];
  for (;;) {
    const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, MSG_DONTWAIT);
    if (n > 0) {
      c.drained += static_cast<std::size_t>(n);
      if (c.drained > c.drain_limit) return Close(c);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return Return(c);
    } else {
      return Close(c);  // the client closed: done
    }
  }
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
    // Handed either output to send (and perhaps a connection to end), or a request.
    if (!c->output.empty() || c->close_after_output) {
      const bool sent = Send(*c, "", true);
      if (!sent) {
        Close(*c);
        continue;
      }
      if (c->close_after_output) {
        Drain(*c);
        continue;
      }
    }
    ServeOnWorker(*c);
  }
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
  ::close(c.fd);
  shard.connections.erase(&c);  // frees c
  --open_connections_;
}

void EventServer::Sweep(Shard& shard) {
  const auto now = Clock::now();
  {
    std::lock_guard<std::mutex> lock(shard.mutex);
    std::vector<Connection*> expired;
    for (const auto& [c, owned] : shard.connections) {
      // A busy connection is its worker's: none of its other fields may be read here.
      if (c->busy) continue;
      const Clock::duration allowed = c->draining ? c->drain_time : options_.keep_alive_timeout;
      if (now - c->idle_since > allowed) expired.push_back(c);
    }
    for (Connection* c : expired) CloseLocked(shard, *c);
  }
  // glibc keeps freed chunks for reuse: after a burst (connections' buffers, a
  // fleet read, parsed uploads) that would be its peak for good.
  const std::int64_t now_s =
      std::chrono::duration_cast<std::chrono::seconds>(now.time_since_epoch()).count();
  std::int64_t last = last_trim_s_;
  if (now_s - last >= kTrimEvery.count() && last_trim_s_.compare_exchange_strong(last, now_s)) {
    ::malloc_trim(0);
  }
}

}  // namespace imucal
