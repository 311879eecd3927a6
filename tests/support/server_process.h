// A topovox-server child process on 127.0.0.1 with an ephemeral port, for the tests that need
// the real executable (signals, exit status, other clients).
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace topovox::test {

class ServerProcess {
 public:
  // Starts `binary --listen 127.0.0.1:0 extra...` with stderr to `log_path`; port() is read from
  // the line it prints once it listens.
  ServerProcess(const std::string& binary, const std::vector<std::string>& extra,
                const std::string& log_path) {
    // Everything the child needs is made before fork: it only calls async-signal-safe functions.
    std::vector<std::string> args = {binary, "--listen", "127.0.0.1:0"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int err = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    int out[2];
    if (pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], 1);
      if (err >= 0) dup2(err, 2);
      close(out[0]);
      execv(argv[0], argv.data());
      _exit(127);
    }
    if (err >= 0) close(err);
    close(out[1]);
    FILE* f = fdopen(out[0], "r");
    char line[256];
    if (f && std::fgets(line, sizeof line, f)) {
      first_line_ = line;
      const std::string& s = first_line_;
      const size_t colon = s.rfind(':');
      if (colon != std::string::npos) port_ = std::atoi(s.c_str() + colon + 1);
    }
    if (f) std::fclose(f);
  }
  ~ServerProcess() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  int port() const { return port_; }
  // What the server printed first ("topovox-server: MODE, listening on HOST:PORT").
  const std::string& first_line() const { return first_line_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  void signal(int sig) const { kill(pid_, sig); }
  // The exit status (-1: killed by a signal or still running at the timeout).
  int wait_exit(double timeout_s) {
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(int64_t(timeout_s * 1e3));
    while (std::chrono::steady_clock::now() < until) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::string first_line_;
  bool reaped_ = false;
};

}  // namespace topovox::test
