// Tells ThreadSanitizer what gRPC's own synchronisation guarantees: Debian's gRPC is not built
// with it, so the service's state, built on the thread that starts the server and reaching the
// handlers through gRPC's queues, looked like a race in every report (scripts/tsan.sh). Nothing
// outside a TOPOVOX_TSAN build.
#pragma once

#if defined(TOPOVOX_TSAN)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace topovox::service {

// After the object is built, before gRPC may hand it to another thread.
inline void published_to_grpc(const void* object) {
#if defined(TOPOVOX_TSAN)
  __tsan_release(const_cast<void*>(object));
#else
  (void)object;
#endif
}

// At the start of a handler that gRPC runs on one of its threads.
inline void received_from_grpc(const void* object) {
#if defined(TOPOVOX_TSAN)
  __tsan_acquire(const_cast<void*>(object));
#else
  (void)object;
#endif
}

}  // namespace topovox::service
