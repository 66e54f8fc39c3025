// Lines for stderr (the access log), written by a thread of their own: a write(2)
// that blocks (a slow disk, a full pipe to a log collector) holds that thread, not
// the threads answering requests.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

namespace imucal {

class StderrWriter {
 public:
  // The process's one writer, started on first use; at exit it writes what is
  // left and stops.
  static StderrWriter& Get();

  // Queues whole lines ("...\n"), which leave in order, within 20 ms, and never
  // interleave with others. Waits only while 16 MB are already queued (stderr stuck).
  void Append(std::string_view lines);

  ~StderrWriter();

 private:
  StderrWriter();
  void Run();

  static constexpr std::size_t kMaxQueuedBytes = 16u << 20;
  // A write waits this long for lines to gather, or until this many are queued.
  static constexpr std::chrono::milliseconds kGatherTime{20};
  static constexpr std::size_t kWriteBytes = 64u << 10;
  std::mutex mutex_;
  std::condition_variable queued_, room_;
  std::string queue_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace imucal
