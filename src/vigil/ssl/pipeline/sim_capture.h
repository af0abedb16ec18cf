#pragma once
// A simulated SSL scenario written as a capture: the standard log (geometry
// about every 3 s, one wrapper packet per camera frame) and the truth files
// PREFIX.sim_ball.csv / PREFIX.sim_robots.csv, the grSim captures' layout.

#include <cstddef>
#include <string>

#include "vigil/ssl/sim/ssl_scenario.h"

namespace vigil {

struct SimCaptureSummary {
  std::size_t detection_packets = 0;
  std::size_t geometry_packets = 0;
};

SimCaptureSummary write_sim_capture(const sim::SimOutput& s, const std::string& log_path,
                                    const std::string& truth_prefix);

}  // namespace vigil
