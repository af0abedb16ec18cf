#pragma once
// Impacts files: when the robot (or a hand) struck a ball. CSV with header
// `t_s` and optionally `x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s` (the striking
// body's position and velocity at the impact); further columns are ignored.
// Bad lines (not numbers, NaN, time going backwards) are counted, named and
// skipped; the good ones are kept.

#include <filesystem>
#include <string>
#include <vector>

#include "vigil/stereo/measurements/impact.h"

namespace vigil {

struct ImpactsFile {
  std::vector<ImpactReport> impacts;  // in time order
  long bad_lines = 0;
  std::vector<std::string> problems;  // the first few, "line N: why"
  std::string error;                  // the file could not be used at all
  bool ok() const { return error.empty(); }
};

ImpactsFile read_impacts_file(const std::filesystem::path& path);

}  // namespace vigil
