// The LRU scene cache (see scene_cache.h).
#include "scene_cache.h"

namespace topovox::service {

std::shared_ptr<const wire::SceneData> SceneCache::get(const std::string& key) {
  std::lock_guard lock(mutex_);
  auto it = index_.find(key);
  if (it == index_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->scene;
}

void SceneCache::evict_locked(std::list<Entry>::iterator it) {
  bytes_ -= it->scene->bytes;
  if (uint64_t& owned = owner_bytes_[it->owner]; (owned -= it->scene->bytes) == 0)
    owner_bytes_.erase(it->owner);
  index_.erase(it->key);
  lru_.erase(it);
}

bool SceneCache::put(const std::string& key, const std::string& owner,
                     std::shared_ptr<const wire::SceneData> scene, uint64_t owner_limit) {
  std::lock_guard lock(mutex_);
  if (scene->bytes > capacity_ || scene->bytes > owner_limit) return false;
  if (auto it = index_.find(key); it != index_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second);
    return true;
  }
  // The owner's oldest scenes make room for its new one; nobody else's are touched for it.
  for (auto it = lru_.end();
       it != lru_.begin() && owner_bytes_[owner] + scene->bytes > owner_limit;) {
    --it;
    if (it->owner != owner) continue;
    evict_locked(it++);
  }
  bytes_ += scene->bytes;
  owner_bytes_[owner] += scene->bytes;
  lru_.push_front(Entry{key, owner, std::move(scene)});
  index_[key] = lru_.begin();
  while (bytes_ > capacity_) evict_locked(std::prev(lru_.end()));
  return true;
}

std::pair<uint64_t, uint64_t> SceneCache::usage() const {
  std::lock_guard lock(mutex_);
  return {lru_.size(), bytes_};
}

}  // namespace topovox::service
