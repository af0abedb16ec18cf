// Tracker options from a YAML file: a map of the dotted option names of
// visit_options() (nested maps work too: `ball_filter: {accel_sigma_m_s2: 1}`).
// Unknown keys are errors, so a typo never silently keeps a default.
#pragma once

#include "vigil/ssl/world/tracker_options.h"

#include <string>

namespace vigil {

/// Reads path over defaults. Throws std::runtime_error naming the file, the
/// key and what is wrong; the result has passed IsValid().
TrackerOptions load_tracker_options(const std::string& path, TrackerOptions defaults = {});

/// The resolved options as YAML (what a run printed at startup).
std::string tracker_options_yaml(const TrackerOptions& options);

}  // namespace vigil
