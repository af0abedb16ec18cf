#include "vigil/cli/command_registry.h"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

namespace vigil::cli {

std::vector<CommandSetup>& registered_commands() {
  static std::vector<CommandSetup> setups;
  return setups;
}

int register_command(CommandSetup setup) {
  registered_commands().push_back(setup);
  return 0;
}

namespace {

// Edit distance, for "did you mean".
std::size_t distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string nearest_hint(const std::string& word, const std::vector<std::string>& names) {
  std::string best;
  std::size_t best_d = 3;  // more than two edits away is no hint
  for (const std::string& n : names) {
    const std::size_t d = n.rfind(word, 0) == 0 ? 0 : distance(word, n);  // a prefix is as good as a match
    if (d < best_d) {
      best = n;
      best_d = d;
    }
  }
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

}  // namespace

int run_commands(int argc, char** argv, const std::string& description, void (*extra)(CLI::App&)) {
  CLI::App app{description};
  app.require_subcommand(1);
  app.set_version_flag("--version", "vigil 0.1.0");
  for (auto setup : registered_commands()) setup(app);
  if (extra != nullptr) extra(app);
  if (argc >= 2 && argv[1][0] != '-') {
    const std::string word = argv[1];
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), word) == names.end()) {
      std::cerr << "vigil: '" << word << "' is not a command" << nearest_hint(word, names)
                << "; `" << std::filesystem::path(argv[0]).filename().string() << " --help` lists them\n";
      return 2;
    }
  }
  // One rule for exit codes (README, "Exit codes"): 0 done, 1 failed while
  // running (a file that cannot be read or written, bad data, a socket that
  // cannot be opened), 2 misused (the command line is wrong).
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {  // a command's own result
    return e.get_exit_code() == 0 ? 0 : e.get_exit_code() == 2 ? 2 : 1;
  } catch (const CLI::ParseError& e) {  // --help, --version, or a wrong command line
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::cerr << "vigil: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace vigil::cli
