// SIGINT and SIGTERM end a long-running command cleanly (serve, view,
// replay --view, stereo): the handler only sets a flag that the command's
// loop reads, and the loop then says what it did, moves its files into
// place and exits 0. A second signal ends the process at once, for a loop
// stuck waiting on a device.
#pragma once

#include <atomic>
#include <csignal>
#include <cstdlib>

namespace vigil::cli {

inline std::atomic<bool>& stop_requested() {
  static std::atomic<bool> flag{false};
  return flag;
}

/// Installs the handlers; from then on stop_requested() turns true at the
/// first SIGINT or SIGTERM.
inline void stop_on_signals() {
  stop_requested() = false;
  auto handler = [](int sig) {
    if (stop_requested().exchange(true)) std::_Exit(128 + sig);  // the second: no more waiting
  };
  std::signal(SIGINT, handler);
  std::signal(SIGTERM, handler);
}

}  // namespace vigil::cli
