// A TCP relay on 127.0.0.1 in front of a server, counting the bytes it passes from the server to
// its clients and optionally holding them after a given count: a test knows for certain that a
// stream has started (and how far it got) before it stops or kills the server behind it.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace topovox::test {

class TcpRelay {
 public:
  // Relays every connection to 127.0.0.1:`target_port`. From the server to the client only the
  // first `hold_after` bytes (over all connections) pass until release().
  explicit TcpRelay(int target_port, uint64_t hold_after = UINT64_MAX)
      : target_port_(target_port), hold_after_(hold_after) {
    listener_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a = loopback(0);
    socklen_t len = sizeof a;
    if (listener_ < 0 || bind(listener_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        listen(listener_, 16) != 0 ||
        getsockname(listener_, reinterpret_cast<sockaddr*>(&a), &len) != 0)
      return;
    port_ = ntohs(a.sin_port);
    acceptor_ = std::thread([this] { accept_loop(); });
  }
  ~TcpRelay() {
    stop_ = true;
    if (acceptor_.joinable()) acceptor_.join();  // then nothing adds to pumps_
    for (std::thread& t : pumps_) t.join();
    if (listener_ >= 0) close(listener_);
  }
  TcpRelay(const TcpRelay&) = delete;
  TcpRelay& operator=(const TcpRelay&) = delete;

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  // Waits until at least `bytes` have passed to the clients; false after `timeout_s`.
  bool wait_downstream(uint64_t bytes, double timeout_s) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                        [&] { return downstream_.load() >= bytes; });
  }
  // Lets everything through from now on (what the server sent meanwhile, then the rest).
  void release() { released_ = true; }

 private:
  static sockaddr_in loopback(int port) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(uint16_t(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    return a;
  }

  // The loops poll with a short timeout only to notice the destructor's stop_.
  static constexpr int kPollMs = 50;

  void accept_loop() {
    while (!stop_) {
      pollfd p{listener_, POLLIN, 0};
      if (poll(&p, 1, kPollMs) <= 0) continue;
      const int client = accept4(listener_, nullptr, nullptr, SOCK_CLOEXEC);
      if (client < 0) continue;
      const int server = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
      const sockaddr_in a = loopback(target_port_);
      if (server < 0 || connect(server, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
        close(client);
        if (server >= 0) close(server);
        continue;
      }
      pumps_.emplace_back([this, client, server] { pump(client, server); });
    }
  }

  // How many bytes may pass to the client now (0: held).
  size_t downstream_allowance(size_t want) const {
    if (released_) return want;
    const uint64_t done = downstream_.load();
    return done >= hold_after_ ? 0 : size_t(std::min<uint64_t>(want, hold_after_ - done));
  }

  // Copies both ways until either side closes.
  void pump(int client, int server) {
    char buf[16384];
    while (!stop_) {
      const size_t allowed = downstream_allowance(sizeof buf);
      // While held, the server side is not polled at all (not even for its hang-up).
      pollfd p[2] = {{client, POLLIN, 0}, {allowed > 0 ? server : -1, POLLIN, 0}};
      if (poll(p, 2, kPollMs) < 0) break;
      if (p[0].revents & (POLLIN | POLLHUP | POLLERR)) {
        const ssize_t n = read(client, buf, sizeof buf);
        if (n <= 0 || !write_all(server, buf, size_t(n))) break;
      }
      if (allowed > 0 && (p[1].revents & (POLLIN | POLLHUP | POLLERR))) {
        const ssize_t n = read(server, buf, allowed);
        if (n <= 0 || !write_all(client, buf, size_t(n))) break;
        {
          std::lock_guard lock(mutex_);
          downstream_ += uint64_t(n);
        }
        cv_.notify_all();
      }
    }
    close(client);
    close(server);
  }

  static bool write_all(int fd, const char* data, size_t n) {
    while (n > 0) {
      const ssize_t w = send(fd, data, n, MSG_NOSIGNAL);
      if (w <= 0) return false;
      data += w;
      n -= size_t(w);
    }
    return true;
  }

  const int target_port_;
  const uint64_t hold_after_;
  int listener_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false}, released_{false};
  std::atomic<uint64_t> downstream_{0};
  std::mutex mutex_;
  std::condition_variable cv_;
  std::thread acceptor_;
  std::vector<std::thread> pumps_;  // one per connection, added by the acceptor only
};

}  // namespace topovox::test
