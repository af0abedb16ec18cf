// SIGINT and SIGTERM end a long-running command cleanly (serve, view,
// replay --view): the handler only sets a flag that the command's loop
// reads, and the loop then says what it did and exits 0.
#pragma once

#include <atomic>
#include <csignal>

namespace vigil::cli {

inline std::atomic<bool>& stop_requested() {
  static std::atomic<bool> flag{false};
  return flag;
}

/// Installs the handlers; from then on stop_requested() turns true at the
/// first SIGINT or SIGTERM.
inline void stop_on_signals() {
  stop_requested() = false;
  auto handler = [](int) { stop_requested() = true; };
  std::signal(SIGINT, handler);
  std::signal(SIGTERM, handler);
}

}  // namespace vigil::cli
