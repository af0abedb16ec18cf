// A deterministic Small Size League world for tests, demos and experiments:
// robots driving to random waypoints, a ball that is kicked or chipped
// between them, flies, bounces and rolls under the two-phase model, bounces
// off robots and the boundary wall, leaves the field and is placed back;
// seen by a grid of calibrated overhead cameras with overlapping views
// (SSL-Vision's camera model, ssl/sim/ssl_camera_model.h), pixel noise,
// per-camera latency and jitter, detections that vanish, bursts of false
// balls and packets duplicated by a second sender. The same seed gives the
// same world, frame for frame.
//
// Detections are made the way SSL-Vision makes them: the true 3D centre is
// projected into each camera, noise is added to the pixel, the object is
// kept only if that pixel is inside the image, and the pixel is
// back-projected onto the plane of the object's assumed height (the ball's
// radius, the robots' height). A flying ball is therefore reported where the
// camera's ray through it meets that plane, a different place per camera.
#pragma once

#include "vigil/ssl/eval/ground_truth.h"
#include "vigil/ssl/measurements/camera_frame.h"
#include "vigil/ssl/measurements/field_geometry.h"

#include "vigil/ssl/sim/ssl_camera_model.h"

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
  /// Share of kicks that are chips: launched at chip_speed (total, m/s) and
  /// chip_angle above the floor.
  double chip_share = 0.0;
  double chip_speed_min_m_s = 2.5, chip_speed_max_m_s = 5.0;
  double chip_angle_min_rad = 0.5, chip_angle_max_rad = 1.0;
  /// The ball really decelerates like this...
  BallModelStraightTwoPhase true_ball{-3.5, -0.4, 0.7};
  /// ...while the geometry packets publish this (deliberately off, as in
  /// grSim, so that the tracker has to learn).
  BallModelStraightTwoPhase published_ball{-3.0, -0.26, 0.64};
  /// Chip bounces: the true floor keeps the measured restitution 0.56
  /// (ssl-wire.md, 5); the published model is a leading team's values.
  BallModelChipFixedLoss true_chip{0.75, 0.90, 0.56};
  BallModelChipFixedLoss published_chip{0.80, 0.85, 0.47};
  /// The field (Division A by default) and the camera grid over it and its
  /// 0.7 m margins: 2 x 2 as in Division B and grSim, 4 x 2 for Division A.
  double field_length_m = 12.0, field_width_m = 9.0;
  int camera_columns = 2, camera_rows = 2;
  double camera_height_m = 4.0;
  double lens_distortion = 0.1;
  int image_width_px = 1280, image_height_px = 1024;
  /// The height SSL-Vision is configured to back-project robots onto.
  double robot_height_m = 0.15;
  /// Detection noise, given as what it amounts to on the object's plane
  /// straight below a camera: each camera adds Gaussian noise of
  /// pixel_noise_px() per pixel axis. Away from the nadir the same pixel
  /// noise covers more ground (longer and slanted rays), as in real vision.
  double noise_xy_m = 0.003;
  double noise_angle_rad = 0.035;
  /// The vision reports each ball's height and the point straight below it
  /// (as grSim does with its projection of airborne balls turned off),
  /// instead of the ground projection of a flying ball.
  bool report_ball_height = false;
  double ball_vanish_p = 0.0;     // per camera and frame
  double robot_vanish_p = 0.0;
  double false_ball_rate_hz = 0.0;  // bursts per second
  int false_ball_burst_frames = 5;  // mean length
  double duplicate_packet_p = 0.0;  // a second sender repeats a packet
  double latency_s = 0.030, latency_jitter_s = 0.004;
  double capture_jitter_s = 0.0005;
  /// Each camera's clock is off by a fixed amount, uniform in [-x, x] per
  /// camera (drawn from its own stream: the world is the same with or
  /// without): t_capture is stamped on that clock, receive times are not.
  double camera_clock_offset_s = 0.0;
  double unix_epoch_s = 1.7e9;      // t_capture is Unix time, as in real vision
  double robot_restitution = 0.5;
  double wall_restitution = 0.4;    // the boundary wall at the edge of the 0.7 m margins
  double wall_tangential_keep = 1.0;  // speed along the wall kept in a bounce
  /// A ball rolling into the wall climbs it and hops back with this upward
  /// speed per m/s of its speed into the wall (grSim's: about 0.25; 0: it
  /// stays on the floor).
  double wall_hop_per_speed = 0.0;
  /// The boundary width the geometry publishes; < 0: where the wall really
  /// stands (grSim's end walls stand further out than it says).
  double published_boundary_width_m = -1.0;
};

/// Applies a named scenario's settings (match, passes, chips, false-balls,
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

/// The calibrated cameras of a scenario (fixed by its layout, not its seed).
std::vector<RigCamera> scenario_cameras(const ScenarioOptions& o);

/// The pixel noise (1 sigma per axis) of one camera for objects whose centre
/// is at height_m: noise_xy_m * focal length / (camera height - height_m),
/// so that it is noise_xy_m on that plane straight below the camera.
double pixel_noise_px(const ScenarioOptions& o, const SslCameraModel& camera, double height_m);

/// Runs the scenario. progress(fraction) is called now and then if set.
SimOutput run_scenario(const ScenarioOptions& o, const std::function<void(double)>& progress = {});

}  // namespace vigil::sim
