// A deterministic Small Size League world for tests, demos and experiments:
// robots driving to random waypoints, a ball that is kicked between them and
// rolls under the two-phase model, bounces off robots, leaves the field and
// is placed back; seen by a ring of overhead cameras with overlapping views,
// Gaussian noise, per-camera latency and jitter, detections that vanish,
// bursts of false balls and packets duplicated by a second sender.
// The same seed gives the same world, frame for frame.
#pragma once

#include "vigil/eval/ground_truth.h"
#include "vigil/measurements/camera_frame.h"
#include "vigil/measurements/field_geometry.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vigil::sim {

struct ScenarioOptions {
  std::string name = "match";
  std::uint64_t seed = 1;
  double duration_s = 60.0;
  double fps = 60.0;
  int robots_per_team = 6;
  double robot_max_speed_m_s = 2.0;
  double robot_accel_m_s2 = 3.0;
  double kick_interval_s = 3.0;       // mean time between kicks
  double kick_speed_min_m_s = 1.0, kick_speed_max_m_s = 6.0;
  /// The ball really decelerates like this...
  BallModelStraightTwoPhase true_ball{-3.5, -0.4, 0.7};
  /// ...while the geometry packets publish this (deliberately off, as in
  /// grSim, so that the tracker has to learn).
  BallModelStraightTwoPhase published_ball{-3.0, -0.26, 0.64};
  double noise_xy_m = 0.003;
  double noise_angle_rad = 0.035;
  double ball_vanish_p = 0.0;     // per camera and frame
  double robot_vanish_p = 0.0;
  double false_ball_rate_hz = 0.0;  // bursts per second
  int false_ball_burst_frames = 5;  // mean length
  double duplicate_packet_p = 0.0;  // a second sender repeats a packet
  double latency_s = 0.030, latency_jitter_s = 0.004;
  double capture_jitter_s = 0.0005;
  double unix_epoch_s = 1.7e9;      // t_capture is Unix time, as in real vision
  double robot_restitution = 0.5;
};

/// Applies a named scenario's settings (match, passes, false-balls,
/// occlusion, lossy); throws std::invalid_argument for unknown names.
ScenarioOptions scenario(const std::string& name, std::uint64_t seed, double duration_s);
std::vector<std::string> scenario_names();

struct SimPacket {
  TimeNs receive_time_ns = 0;
  CameraFrame frame;
};

struct SimOutput {
  FieldGeometry geometry;       // what vision publishes (published ball model)
  std::vector<SimPacket> packets;  // in receive order
  GroundTruth truth;            // per frame, t = t_capture
};

/// Runs the scenario. progress(fraction) is called now and then if set.
SimOutput run_scenario(const ScenarioOptions& o, const std::function<void(double)>& progress = {});

}  // namespace vigil::sim
