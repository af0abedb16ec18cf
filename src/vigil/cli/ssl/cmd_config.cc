// vigil config [--config FILE]: prints every tracker option with its
// resolved value, as YAML that --config accepts back.
#include "vigil/cli/command_registry.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/ssl/sources/config/tracker_config.h"

#include <iostream>
#include <memory>

namespace vigil::cli {
namespace {

void setup_config(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("config", "Print the tracker options (defaults, or a file's), as YAML for --config");
  cmd->add_option("--config", *path, "tracker options file to read over the defaults")->check(CLI::ExistingFile);
  cmd->callback([path] { std::cout << tracker_options_yaml(tracker_options_from(*path)) << "\n"; });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_config);
}  // namespace vigil::cli
