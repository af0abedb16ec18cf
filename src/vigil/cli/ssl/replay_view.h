// `vigil replay IN.log --view`: the log played into the live view instead
// of into files, paced at real time (or faster, slower, as fast as the
// machine goes), with pause, step one frame, seek and speed from the page.
#pragma once

#include <string>

namespace vigil::cli {

struct ReplayViewArgs {
  std::string in, config;
  std::string http = "127.0.0.1:8080";
  double speed = 1.0;  // times real time; 0: as fast as the machine goes
};

/// Serves until SIGINT or SIGTERM (the end of the log pauses). Returns the
/// exit code.
int run_replay_view(const ReplayViewArgs& args);

}  // namespace vigil::cli
