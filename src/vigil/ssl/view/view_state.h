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
};

/// JSON of one update. frames: each camera's newest frame, by camera id.
std::string view_state_json(const WorldState& world, const FieldGeometry& field,
                            const std::map<int, CameraFrame>& frames, const ViewSource& source);

}  // namespace vigil::view
