// Lines for stderr (the access log and the service's log), written by a thread of
// their own, and never waited for: a log consumer that stops reading (a full pipe
// to a collector, a stalled socket) costs lines, never a request or a stop.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

namespace imucal {

class StderrWriter {
 public:
  // The process's one writer, started on first use; at exit it writes what is
  // left for at most kStopTime and stops.
  static StderrWriter& Get();

  // Queues whole lines ("...\n"), which leave in order, within 20 ms, and never
  // interleave with others. Never waits: with kMaxQueuedBytes already queued the
  // lines are dropped and counted, and a later line says how many.
  void Append(std::string_view lines);

  // Lines dropped since the process started.
  std::uint64_t Dropped() const { return dropped_.load(std::memory_order_relaxed); }

  ~StderrWriter();

 private:
  StderrWriter();
  void Run();
  // Writes `text` to fd_, waiting for room in pieces of 100 ms; false once the
  // stop's deadline has passed or stderr is closed (the rest is dropped).
  bool Write(std::string_view text);

  static constexpr std::size_t kMaxQueuedBytes = 16u << 20;
  // A write waits this long for lines to gather, or until this many are queued.
  static constexpr std::chrono::milliseconds kGatherTime{20};
  static constexpr std::size_t kWriteBytes = 64u << 10;
  static constexpr std::chrono::seconds kStopTime{2};
  // stderr opened anew without blocking when it is a pipe; stderr itself otherwise
  // (a socket is then written with MSG_DONTWAIT, a file or a terminal as it is).
  int fd_ = 2;
  bool socket_ = false;
  std::mutex mutex_;
  std::condition_variable queued_;
  std::string queue_;
  std::atomic<std::uint64_t> dropped_{0};
  std::uint64_t reported_ = 0;  // drops already said in a line; the writer's
  bool stopping_ = false;
  std::chrono::steady_clock::time_point stop_deadline_;
  std::thread thread_;
};

}  // namespace imucal
