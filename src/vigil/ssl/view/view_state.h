// What the live view shows, as one JSON text per update: the field, the
// tracked world (every ball hypothesis with its covariance, score and
// visibility, the robots, the kick and where it will stop), each camera's
// latest raw detections, and the counters that say how the input is. The
// page (page/index.html) draws it; docs/outputs.md lists the fields.
#pragma once

#include "vigil/ssl/measurements/camera_frame.h"
#include "vigil/ssl/measurements/field_geometry.h"
#include "vigil/ssl/world/tracker.h"
#include "vigil/ssl/world/world_state.h"

#include <Eigen/Core>

#include <cmath>
#include <map>
#include <string>
#include <vector>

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

/// What only a command that runs the tracker itself can show (serve,
/// replay --view): the tracker's mind beyond the world state.
struct TrackerView {
  std::vector<Eigen::Vector3d> ball_path_m;  // the primary ball predicted ahead, every path_step_s
  double path_step_s = 0.1;
  struct Camera {
    int id = 0;
    std::uint64_t frames = 0;
    double rate_hz = 0.0;
    double latency_s = NAN;  // NaN: vision stamps another clock (a simulator's)
  };
  std::vector<Camera> cameras;
  double step_us = NAN;  // tracker time per camera packet, mean
};

/// The primary ball's path over the next horizon_s, and each camera's
/// rate and latency, from the tracker as it is at t.
TrackerView tracker_view(const Tracker& tracker, TimeS t, double horizon_s = 1.0, double step_s = 0.1);

/// JSON of one update. frames: each camera's newest frame, by camera id.
std::string view_state_json(const WorldState& world, const FieldGeometry& field,
                            const std::map<int, CameraFrame>& frames, const ViewSource& source,
                            const TrackerView* tracker = nullptr);

}  // namespace vigil::view
