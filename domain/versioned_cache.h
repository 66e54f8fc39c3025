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
#include <list>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <unordered_map>
#include <utility>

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
  // At most `max_entries` keys, in the order they were last put.
  class Bounded {
   public:
    Bounded(std::size_t max_entries, std::atomic<std::uint64_t>* evictions)
        : max_entries_(max_entries), evictions_(evictions) {}

    std::optional<Value> Find(const std::string& key) const {
      const auto it = map_.find(key);
      if (it == map_.end()) return std::nullopt;
      return it->second.first;
    }

    void Put(const std::string& key, Value value) {
      if (const auto it = map_.find(key); it != map_.end()) {
        it->second.first = std::move(value);
        order_.splice(order_.end(), order_, it->second.second);
        return;
      }
      if (map_.size() >= max_entries_ && !order_.empty()) {
        map_.erase(order_.front());
        order_.pop_front();
        evictions_->fetch_add(1, std::memory_order_relaxed);
      }
      order_.push_back(key);
      map_.emplace(key, std::make_pair(std::move(value), std::prev(order_.end())));
    }

    void Clear() {
      map_.clear();
      order_.clear();
    }

   private:
    std::size_t max_entries_;
    std::atomic<std::uint64_t>* evictions_;
    std::list<std::string> order_;  // front: put longest ago
    std::unordered_map<std::string, std::pair<Value, std::list<std::string>::iterator>> map_;
  };

  // Versions only grow; a request that read an older one changes nothing.
  void Advance(std::int64_t version) {
    if (version <= version_) return;
    version_ = version;
    entries_.Clear();
  }

  std::shared_mutex mutex_;
  std::int64_t version_ = -1;
  std::atomic<std::uint64_t> evictions_{0};
  Bounded entries_;
  Bounded last_known_;
};

}  // namespace imucal
