// The server's cache of validated scenes by key (the content hash, scoped by its owner when
// scenes are not shared across tokens), least recently used evicted first, bounded in bytes in
// all and per owner. Thread-safe.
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

  // The scene under `key` (now the most recently used), or nullptr.
  std::shared_ptr<const wire::SceneData> get(const std::string& key);
  // Keeps `scene` under `key`, its bytes charged to `owner` (the token's name; empty without
  // authentication). First the owner's own least recently used scenes leave until its scenes
  // fit `owner_limit`, then anyone's beyond the capacity. False when the scene alone is larger
  // than the cache or than `owner_limit`. A key already held is only made most recently used.
  bool put(const std::string& key, const std::string& owner,
           std::shared_ptr<const wire::SceneData> scene, uint64_t owner_limit = UINT64_MAX);
  std::pair<uint64_t, uint64_t> usage() const;  // scenes, bytes

 private:
  struct Entry {
    std::string key, owner;
    std::shared_ptr<const wire::SceneData> scene;
  };
  void evict_locked(std::list<Entry>::iterator it);

  mutable std::mutex mutex_;
  uint64_t capacity_;
  uint64_t bytes_ = 0;
  std::list<Entry> lru_;
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
  std::unordered_map<std::string, uint64_t> owner_bytes_;
};

}  // namespace topovox::service
