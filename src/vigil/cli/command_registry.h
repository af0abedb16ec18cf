// Each subcommand lives in its own file and registers itself here, so adding
// a command never touches a main. A command's setup function adds a
// subcommand to the app and installs its callback; the callback reports
// failure by throwing CLI::RuntimeError(exit_code) after printing why.
#pragma once

#include <CLI/CLI.hpp>

#include <vector>

namespace vigil::cli {

using CommandSetup = void (*)(CLI::App& app);

/// The setups registered so far, in static-initialisation order.
std::vector<CommandSetup>& registered_commands();

/// Adds a setup; returns a dummy so it can initialise a static. The only
/// work done before main: one pointer appended.
int register_command(CommandSetup setup);

/// Builds the app from every registered command (and `extra`, which may add
/// more), parses argv and runs the chosen command. Returns the exit code.
int run_commands(int argc, char** argv, const std::string& description, void (*extra)(CLI::App&) = nullptr);

}  // namespace vigil::cli

#define VIGIL_REGISTER_COMMAND(setup_fn) \
  [[maybe_unused]] static const int vigil_registered_##setup_fn = ::vigil::cli::register_command(&setup_fn)
