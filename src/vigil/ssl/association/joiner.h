// The Joiner (paper 001, section 4.1): the frames that several cameras took
// at one instant become one set of world observations.
//
// Each detection gets the duty-zone confidence C of its camera. Detections of
// one object from different cameras that lie within a join radius become one
// observation. Where the paper keeps the position of the most confident
// camera, vigil by default fuses them, weighting each by C: for independent
// camera noise that is the minimum-variance estimate, and the fused
// observation's weight (the sum of the C's) tells the filter how much
// better it is than one camera's. Two detections from the same camera are
// never joined: one camera seeing two balls close together saw two balls.
#pragma once

#include "vigil/ssl/association/camera_registry.h"
#include "vigil/ssl/measurements/camera_frame.h"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace vigil {

struct JoinerOptions {
  double ball_join_radius_m = 0.08;   // noise is ~3 mm; balls are 43 mm wide
  double robot_join_radius_m = 0.15;  // robots are 180 mm wide
  /// true: confidence-weighted fusion; false: the paper's "most confident wins".
  bool fuse = true;
};

struct JoinedBall {
  Eigen::Vector2d p_F_m = Eigen::Vector2d::Zero();
  double weight = 0.0;        // sum of duty confidences; scales 1/R
  double z_m = 0.0;           // height when the source reported one (NaN otherwise)
  std::uint32_t camera_mask = 0;
};

/// One camera's ball detection as it came, before joining: a flying ball is
/// seen by each camera at a different ground projection, so the chip
/// detector and filter need the cameras' own reports.
struct BallSighting {
  Eigen::Vector2d p_F_m = Eigen::Vector2d::Zero();
  int camera_slot = -1;
  int joined = -1;  // index of the JoinedBall it went into
  /// The source reported the height (NaN otherwise, as SSL-Vision): then
  /// p_F_m is the ball's own position, not a ground projection.
  double z_m = std::numeric_limits<double>::quiet_NaN();
};

struct JoinedRobot {
  Team team = Team::kYellow;
  int id = 0;
  Eigen::Vector2d p_F_m = Eigen::Vector2d::Zero();
  double orientation_rad = 0.0;  // NaN when no camera sent one
  double weight = 0.0;
  std::uint32_t camera_mask = 0;
};

/// One instant's observations, the input of every filter stage.
struct JoinedStep {
  TimeS t_s = 0.0;
  std::uint32_t camera_mask = 0;  // registry slots that reported at t_s
  std::vector<JoinedBall> balls;
  std::vector<BallSighting> ball_sightings;
  std::vector<JoinedRobot> robots;

  void clear() {
    camera_mask = 0;
    balls.clear();
    ball_sightings.clear();
    robots.clear();
  }
};

/// A frame with the registry slot of its camera.
struct SlottedFrame {
  const CameraFrame* frame = nullptr;
  int slot = -1;
};

/// Joins frames taken at one instant into out (cleared first). The instant
/// is the mean of the frames' t_capture: frames grouped as simultaneous may
/// differ by a little capture jitter, and the mean of positions taken at
/// nearby times is the position at their mean time (to first order). The
/// mean does not depend on the order the frames arrived in.
void join_frames(std::span<const SlottedFrame> frames, const CameraRegistry& cameras, const JoinerOptions& options,
                 JoinedStep& out);

}  // namespace vigil
