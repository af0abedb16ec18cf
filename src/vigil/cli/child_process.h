// A command run as a child process by another command: `vigil report` runs
// its steps and the plotting scripts, `vigil eval --live` runs `vigil
// serve`. posix_spawn (no fork of a threaded parent); the child's output
// shown, hidden, or captured for the parent to read.
#pragma once

#include <chrono>
#include <csignal>
#include <memory>
#include <string>
#include <vector>

namespace vigil::cli {

enum class ChildOutput { kShow, kHideStdout, kHideAll, kCapture };

class ChildProcess {
 public:
  /// Starts argv[0] (a path) with argv. Throws std::system_error (its code
  /// the errno) when it cannot be started.
  ChildProcess(const std::vector<std::string>& argv, ChildOutput output);
  /// Kills a child still running, and reaps it.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  /// kCapture: what it printed (stdout and stderr) so far.
  std::string output() const;
  /// kCapture: waits until its output holds text; false when it did not
  /// within limit, or ended without.
  bool wait_for_output(const std::string& text, std::chrono::milliseconds limit);
  void signal(int sig);
  /// Waits for it to end; one still running after limit is killed. The
  /// exit code, or 128 + the signal that ended it.
  int wait(std::chrono::milliseconds limit = std::chrono::hours(24 * 365));

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Runs argv and waits: the exit code, 128 + signal, or -errno when it could
/// not be started at all (not found).
int run_child(const std::vector<std::string>& argv, ChildOutput output);

}  // namespace vigil::cli
