// The LRU scene cache (see scene_cache.h).
#include "scene_cache.h"

namespace topovox::service {

std::shared_ptr<const wire::SceneData> SceneCache::get(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto it = index_.find(id);
  if (it == index_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->second;
}

bool SceneCache::put(const std::string& id, std::shared_ptr<const wire::SceneData> scene) {
  std::lock_guard lock(mutex_);
  if (scene->bytes > capacity_) return false;
  if (auto it = index_.find(id); it != index_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second);
    return true;
  }
  bytes_ += scene->bytes;
  lru_.emplace_front(id, std::move(scene));
  index_[id] = lru_.begin();
  while (bytes_ > capacity_) {
    bytes_ -= lru_.back().second->bytes;
    index_.erase(lru_.back().first);
    lru_.pop_back();
  }
  return true;
}

std::pair<uint64_t, uint64_t> SceneCache::usage() const {
  std::lock_guard lock(mutex_);
  return {lru_.size(), bytes_};
}

}  // namespace topovox::service
