// Test helpers for end-to-end tests through the CLI: a child process whose
// output we read, that is killed if it overstays (so no test can hang), and
// loopback addresses no other test process uses at the same time.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

namespace vigil::testing {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;


/// A child process whose stdout and stderr go into one pipe that we read.
/// The destructor kills and reaps it if it is still running.
class Child {
 public:
  explicit Child(const std::vector<std::string>& args) {
    int fds[2];
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    out_ = fds[0];
    if (rc != 0) {
      pid_ = -1;
      throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
    }
  }
  ~Child() {
    if (pid_ > 0 && !status_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_ >= 0) close(out_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// Reads output until it contains needle; false after timeout.
  bool wait_for_output(const std::string& needle, milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (output_.find(needle) == std::string::npos) {
      if (Clock::now() >= deadline || !pump(milliseconds(20))) return output_.find(needle) != std::string::npos;
    }
    return true;
  }

  /// The exit code (128 + signal if a signal ended it), or nullopt when it
  /// did not end in time (it is then killed).
  std::optional<int> wait_exit(milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (!status_) {
      pump(milliseconds(10));
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      } else if (Clock::now() >= deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        pump(milliseconds(0));
        return std::nullopt;
      }
    }
    while (pump(milliseconds(0))) {
    }
    return status_;
  }

  void signal(int sig) { kill(pid_, sig); }
  const std::string& output() const { return output_; }

 private:
  /// Reads what the pipe holds, waiting up to wait; false at end of output.
  bool pump(milliseconds wait) {
    pollfd p{out_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(wait.count())) <= 0) return true;
    char buf[4096];
    const ssize_t n = read(out_, buf, sizeof buf);
    if (n <= 0) return false;
    output_.append(buf, static_cast<std::size_t>(n));
    return true;
  }

  pid_t pid_ = -1;
  int out_ = -1;
  std::string output_;
  std::optional<int> status_;
};


/// "prefix.x.y:port", x.y from the pid: no other process running now uses it.
inline std::string per_process_endpoint(const std::string& prefix, std::uint16_t port) {
  const auto pid = static_cast<unsigned>(getpid());
  return prefix + "." + std::to_string((pid >> 8) & 0xffu) + "." + std::to_string(pid & 0xffu) + ":" +
         std::to_string(port);
}
/// A multicast group of our own (administratively scoped 239.255/16).
inline std::string test_endpoint(std::uint16_t port) { return per_process_endpoint("239.255", port); }
/// A unicast address of our own (every 127/8 address is local on Linux).
inline std::string test_unicast(std::uint16_t port) { return per_process_endpoint("127.1", port); }


}  // namespace vigil::testing
