#include "vigil/cli/command_registry.h"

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

int run_commands(int argc, char** argv, const std::string& description, void (*extra)(CLI::App&)) {
  CLI::App app{description};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vigil 0.1.0");
  for (auto setup : registered_commands()) setup(app);
  if (extra != nullptr) extra(app);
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

}  // namespace vigil::cli
