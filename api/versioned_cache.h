// A map of values computed from the store, valid while the store's change version
// (Store::ChangeVersion) stays the same: the first access at a new version empties
// it. Entries computed at an older version are never kept, so a reader never sees
// a value older than the data it was told about. Bounded: when full it is emptied.
// Apart from it, the last value put for each key, kept across versions: what may
// be served when the store cannot be asked (LastKnown).
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <unordered_map>

namespace imucal {

template <typename Value>
class VersionedCache {
 public:
  explicit VersionedCache(std::size_t max_entries) : max_entries_(max_entries) {}

  std::optional<Value> Get(std::int64_t version, const std::string& key) {
    {
      std::shared_lock<std::shared_mutex> lock(mutex_);
      if (version == version_) {
        const auto it = entries_.find(key);
        if (it == entries_.end()) return std::nullopt;
        return it->second;
      }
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
    if (entries_.size() >= max_entries_ && entries_.count(key) == 0) entries_.clear();
    if (last_known_.size() >= max_entries_ && last_known_.count(key) == 0) last_known_.clear();
    last_known_.insert_or_assign(key, value);
    entries_.insert_or_assign(key, std::move(value));
  }

  std::optional<Value> LastKnown(const std::string& key) {
    std::shared_lock<std::shared_mutex> lock(mutex_);
    const auto it = last_known_.find(key);
    if (it == last_known_.end()) return std::nullopt;
    return it->second;
  }

 private:
  // Versions only grow; a request that read an older one changes nothing.
  void Advance(std::int64_t version) {
    if (version <= version_) return;
    version_ = version;
    entries_.clear();
  }

  std::shared_mutex mutex_;
  std::int64_t version_ = -1;
  std::unordered_map<std::string, Value> entries_;
  std::unordered_map<std::string, Value> last_known_;
  std::size_t max_entries_;
};

}  // namespace imucal
