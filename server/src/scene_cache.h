// The server's cache of validated scenes by content hash, least recently used evicted first,
// bounded in bytes. Thread-safe.
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>

#include "topovox/wire/scene.h"

namespace topovox::service {

class SceneCache {
 public:
  explicit SceneCache(uint64_t capacity) : capacity_(capacity) {}

  // The scene under `id` (now the most recently used), or nullptr.
  std::shared_ptr<const wire::SceneData> get(const std::string& id);
  // Keeps `scene` under `id`, evicting the least recently used beyond the capacity. False when
  // the scene alone is larger than the cache.
  bool put(const std::string& id, std::shared_ptr<const wire::SceneData> scene);
  std::pair<uint64_t, uint64_t> usage() const;  // scenes, bytes

 private:
  using Entry = std::pair<std::string, std::shared_ptr<const wire::SceneData>>;
  mutable std::mutex mutex_;
  uint64_t capacity_;
  uint64_t bytes_ = 0;
  std::list<Entry> lru_;
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
};

}  // namespace topovox::service
