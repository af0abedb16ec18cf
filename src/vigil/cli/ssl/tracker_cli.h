// Pieces the tracking subcommands share: the --config option and the run
// summary (what was counted, what the cameras did).
#pragma once

#include "vigil/ssl/world/tracker.h"

#include <CLI/CLI.hpp>

#include <string>

namespace vigil::cli {

/// Default options, or those of the YAML file at config_path (if not empty).
TrackerOptions tracker_options_from(const std::string& config_path);

/// Counters, cameras (rate, latency) and the ball model in use, as text.
std::string tracker_summary(const Tracker& tracker);

}  // namespace vigil::cli
