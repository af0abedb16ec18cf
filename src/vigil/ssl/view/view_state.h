// What the live view shows, as one JSON text per update: the field, the
// tracked world (every ball hypothesis with its covariance, score and
// visibility, the robots, the kick and where it will stop), each camera's
// latest raw detections, and the counters that say how the input is. The
// page (page/index.html) draws it; docs/outputs.md lists the fields.
#pragma once

#include "vigil/ssl/measurements/camera_frame.h"
#include "vigil/ssl/measurements/field_geometry.h"
#include "vigil/ssl/world/world_state.h"

#include <map>
#include <string>

namespace vigil::view {

struct ViewSource {
  std::string mode;         // "live" (serve), "replay" or "view" (another tracker's frames)
  std::string tracker;      // view: the source_name of the tracked frames shown
  double rate_hz = 0.0;     // tracked frames per second
  double speed = 1.0;       // replay: times real time
  bool paused = false;
  double t_from_s = 0.0, t_to_s = 0.0;  // replay: the log's span
  std::uint64_t packets = 0, undecodable = 0;
  /// live: how the receiving clock is mapped onto the vision clock.
  bool clock_known = false;
  double clock_drift = 0.0;       // 0.02: vision's clock runs 2 % slower than ours
  double clock_latency_s = 0.0;   // median latency above the fastest packets
  double horizon_s = 0.0;         // how far past the newest detection the published state is predicted
};

/// JSON of one update. frames: each camera's newest frame, by camera id.
std::string view_state_json(const WorldState& world, const FieldGeometry& field,
                            const std::map<int, CameraFrame>& frames, const ViewSource& source);

}  // namespace vigil::view
