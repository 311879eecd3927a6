// Buffers of the .png writer whose elements start uninitialized: a picture's large buffers are
// filled by parallel loops, which then also fault their pages in, instead of a serial zeroing.
#pragma once

#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace topovox::io::detail {

// An allocator that default-initializes (leaves trivial elements uninitialized) where
// std::allocator value-initializes.
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  using std::allocator<T>::allocator;
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
template <class T>
using BufferOf = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace topovox::io::detail
