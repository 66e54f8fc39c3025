// A map of values computed from the store, valid while the store's change version
// (Store::ChangeVersion) stays the same: the first access at a new version empties
// it. Entries computed at an older version are never kept, so a reader never sees
// a value older than the data it was told about. Apart from it, the last value put
// for each key, kept across versions: what may be served when the store cannot be
// asked (LastKnown). Both hold at most max_entries keys; a new key beyond that
// evicts the key put longest ago, one entry, never all (Evictions counts them).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <utility>

#include "domain/bounded_map.h"

namespace imucal {

template <typename Value>
class VersionedCache {
 public:
  explicit VersionedCache(std::size_t max_entries)
      : entries_(max_entries, &evictions_), last_known_(max_entries, &evictions_) {}

  std::optional<Value> Get(std::int64_t version, const std::string& key) {
    {
      std::shared_lock<std::shared_mutex> lock(mutex_);
      if (version == version_) return entries_.Find(key);
    }
    std::unique_lock<std::shared_mutex> lock(mutex_);
    Advance(version);
    return std::nullopt;
  }

  // `version` is the one read before the value was computed.
  void Put(std::int64_t version, const std::string& key, Value value) {
    std::unique_lock<std::shared_mutex> lock(mutex_);
    Advance(version);
    if (version != version_) return;
    last_known_.Put(key, value);
    entries_.Put(key, std::move(value));
  }

  std::optional<Value> LastKnown(const std::string& key) {
    std::shared_lock<std::shared_mutex> lock(mutex_);
    return last_known_.Find(key);
  }

  // Keys evicted to make room, from either map, since the cache was made.
  std::uint64_t Evictions() const { return evictions_.load(std::memory_order_relaxed); }

 private:
  // Versions only grow; a request that read an older one changes nothing.
  void Advance(std::int64_t version) {
    if (version <= version_) return;
    version_ = version;
    entries_.Clear();
  }

  std::shared_mutex mutex_;
  std::int64_t version_ = -1;
  std::atomic<std::uint64_t> evictions_{0};
  BoundedMap<Value> entries_;
  BoundedMap<Value> last_known_;
};

}  // namespace imucal
