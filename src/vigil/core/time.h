// Time inside vigil is explicit: every measurement carries its capture time
// in seconds (double) on the clock of the vision system that produced it.
// The library never reads a wall clock; callers pass time in.
#pragma once

#include <cstdint>

namespace vigil {

/// Seconds on the vision system's clock (t_capture's clock).
using TimeS = double;

/// Nanoseconds since the Unix epoch, as log files store receive times.
using TimeNs = std::int64_t;

constexpr double kNsPerS = 1e9;

inline TimeS ns_to_s(TimeNs t_ns) { return static_cast<double>(t_ns) / kNsPerS; }
inline TimeNs s_to_ns(TimeS t_s) { return static_cast<TimeNs>(t_s * kNsPerS); }

}  // namespace vigil
