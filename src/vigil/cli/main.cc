// vigil: one binary, subcommands registered by the files beside this one.
#include "vigil/cli/command_registry.h"

#include <algorithm>
#include <iostream>

namespace vigil::cli {

std::vector<CommandSetup>& registered_commands() {
  static std::vector<CommandSetup> setups;
  return setups;
}

int register_command(CommandSetup setup) {
  registered_commands().push_back(setup);
  return 0;
}

}  // namespace vigil::cli

int main(int argc, char** argv) {
  CLI::App app{"vigil: a real-time tracker for fast balls and robots (SSL vision filter, stereo ball sensor)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vigil 0.1.0");
  for (auto setup : vigil::cli::registered_commands()) setup(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "vigil: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
