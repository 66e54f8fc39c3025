// The stderr writer's thread.
#include "server/stderr_writer.h"

#include <unistd.h>

#include <cerrno>

namespace imucal {

StderrWriter& StderrWriter::Get() {
  static StderrWriter writer;
  return writer;
}

StderrWriter::StderrWriter() : thread_([this] { Run(); }) {}

StderrWriter::~StderrWriter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  queued_.notify_one();
  thread_.join();
}

void StderrWriter::Append(std::string_view lines) {
  bool wake = false;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    room_.wait(lock, [this] { return queue_.size() < kMaxQueuedBytes; });
    wake = queue_.empty();
    queue_ += lines;
    wake = wake || queue_.size() >= kWriteBytes;
  }
  if (wake) queued_.notify_one();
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
    room_.notify_all();
    for (std::size_t written = 0; written < text.size();) {
      const ssize_t n = ::write(STDERR_FILENO, text.data() + written, text.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;  // stderr closed: the lines are dropped
      written += static_cast<std::size_t>(n);
    }
    text.clear();
  }
}

}  // namespace imucal
