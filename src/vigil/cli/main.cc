// vigil: the SSL vision filter's commands, registered by the files in ssl/,
// and the juggling sensor's, which it hands to `vigil-stereo` beside it (as
// git hands `git foo` to git-foo). The SSL commands so never load OpenCV or
// GStreamer: start-up costs what the SSL part needs and no more.
#include "vigil/cli/command_registry.h"

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string_view>

#include <unistd.h>

namespace {

struct HandedOff {
  const char* command;
  const char* subcommand;  // nullptr: the whole command
  const char* description;
};

constexpr std::array<HandedOff, 3> kStereoCommands{{
    {"stereo", nullptr, "The juggling sensor on recorded or live images: windows, stereo, 1 kHz output"},
    {"stereo-eval", nullptr, "Score the juggling sensor's output against truth"},
    {"sim", "juggle", "Render a juggling scenario as a stereo image dataset with ground truth"},
}};

bool handed_off(int argc, char** argv) {
  if (argc < 2) return false;
  for (const HandedOff& h : kStereoCommands) {
    if (std::string_view(argv[1]) != h.command) continue;
    if (h.subcommand == nullptr || (argc >= 3 && std::string_view(argv[2]) == h.subcommand)) return true;
  }
  return false;
}

/// Replaces this process with vigil-stereo from the folder of this binary,
/// with the same arguments. Returns only if that fails.
int exec_stereo(char** argv) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path stereo = (ec ? std::filesystem::path(argv[0]) : self).parent_path() / "vigil-stereo";
  execv(stereo.c_str(), argv);
  const int err = errno;
  std::cerr << "vigil: error: '" << argv[1] << "' is run by " << stereo.string() << ", which cannot be started ("
            << std::strerror(err) << "); build it with ./scripts/build.sh\n";
  return 1;
}

/// Lists the handed-off commands in `vigil --help` and `vigil sim --help`.
/// They are never parsed here: main hands them off before.
void list_stereo_commands(CLI::App& app) {
  for (const HandedOff& h : kStereoCommands) {
    CLI::App* parent = &app;
    if (h.subcommand != nullptr) parent = app.get_subcommand(h.command);
    CLI::App* cmd = parent->add_subcommand(h.subcommand != nullptr ? h.subcommand : h.command,
                                           std::string(h.description) + " (run by vigil-stereo)");
    cmd->allow_extras()->prefix_command();
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (handed_off(argc, argv)) return exec_stereo(argv);
  return vigil::cli::run_commands(
      argc, argv, "vigil: a real-time tracker for fast balls and robots (SSL vision filter, stereo ball sensor)",
      &list_stereo_commands);
}
