// A map of at most max_entries keys: a new key beyond that evicts the key put
// longest ago (counted in *evictions). Not synchronised: its owner locks.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <list>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>

namespace imucal {

template <typename Value>
class BoundedMap {
 public:
  BoundedMap(std::size_t max_entries, std::atomic<std::uint64_t>* evictions)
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

}  // namespace imucal
