// The stderr writer's thread.
#include "server/stderr_writer.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

#include "http/log.h"

namespace imucal {

StderrWriter& StderrWriter::Get() {
  static StderrWriter writer;
  return writer;
}

StderrWriter::StderrWriter() {
  struct stat st {};
  if (::fstat(STDERR_FILENO, &st) == 0 && S_ISFIFO(st.st_mode)) {
    // A description of the pipe of its own, so that O_NONBLOCK touches no other
    // process's (the shell's, the container runtime's).
    const int fd = ::open("/proc/self/fd/2", O_WRONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd >= 0) fd_ = fd;
  }
  socket_ = fd_ == STDERR_FILENO && ::fstat(STDERR_FILENO, &st) == 0 && S_ISSOCK(st.st_mode);
  thread_ = std::thread([this] { Run(); });
}

StderrWriter::~StderrWriter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    stop_deadline_ = std::chrono::steady_clock::now() + kStopTime;
  }
  queued_.notify_one();
  thread_.join();
  if (fd_ != STDERR_FILENO) ::close(fd_);
}

void StderrWriter::Append(std::string_view lines) {
  bool wake = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queue_.size() + lines.size() > kMaxQueuedBytes) {
      dropped_.fetch_add(std::max<std::size_t>(1, std::count(lines.begin(), lines.end(), '\n')),
                         std::memory_order_relaxed);
      return;
    }
    wake = queue_.empty();
    queue_ += lines;
    wake = wake || queue_.size() >= kWriteBytes;
  }
  if (wake) queued_.notify_one();
}

bool StderrWriter::Write(std::string_view text) {
  while (!text.empty()) {
    const ssize_t n = socket_ ? ::send(fd_, text.data(), text.size(), MSG_DONTWAIT | MSG_NOSIGNAL)
                              : ::write(fd_, text.data(), text.size());
    if (n > 0) {
      text.remove_prefix(static_cast<std::size_t>(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (stopping_ && std::chrono::steady_clock::now() > stop_deadline_) return false;
      }
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, 100);
    } else {
      return false;  // stderr closed
    }
  }
  return true;
}

void StderrWriter::Run() {
  std::string text;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      queued_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and everything written
      // More lines come while this waits: fewer, larger writes.
      queued_.wait_for(lock, kGatherTime,
                       [this] { return stopping_ || queue_.size() >= kWriteBytes; });
      text.swap(queue_);
    }
    const bool written = Write(text);
    text.clear();
    if (!written) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;  // past the deadline: what is left is dropped
      continue;
    }
    if (const std::uint64_t dropped = Dropped(); dropped > reported_) {
      Log(LogLevel::kWarning, "log lines dropped: stderr was not read fast enough",
          {{"dropped", dropped - reported_}, {"dropped_total", dropped}});
      reported_ = dropped;
    }
  }
}

}  // namespace imucal
