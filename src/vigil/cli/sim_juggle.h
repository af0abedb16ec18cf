// `vigil sim juggle`: the juggling simulator's subcommand. It lives under
// `vigil sim` (cmd_sim.cc adds it), because it is one more scenario family
// of the simulator, with options of its own.
#pragma once

#include <CLI/CLI.hpp>

namespace vigil::cli {

/// Adds `juggle SCENARIO --out DIR ...` as a subcommand of `sim`.
void add_sim_juggle(CLI::App& sim);

}  // namespace vigil::cli
