// Everything the SSL tracker changes while it runs, sized at construction:
// fixed arrays, no pointers, so that a snapshot is a plain copy (the
// tracker keeps snapshots to fold late frames in) and the packet path does
// not allocate.
#pragma once

#include "vigil/common/time.h"
#include "vigil/filters/ball_deceleration_estimator.h"
#include "vigil/filters/ball_filter.h"
#include "vigil/filters/robot_filter.h"
#include "vigil/world/tracker_options.h"
#include "vigil/world/world_state.h"

#include <array>
#include <cstdint>
#include <limits>
#include <optional>

namespace vigil {

struct BallSlot {
  bool active = false;
  std::uint32_t track_id = 0;
  BallFilter filter;
  double score = 0.0;
  TimeS t_created_s = 0.0;
  TimeS t_last_seen_s = 0.0;
  Eigen::Vector2d p_last_seen_m = Eigen::Vector2d::Zero();  // filtered, at t_last_seen
  int seen_count = 0;
  int seen_streak = 0;
  int miss_streak = 0;      // expected-but-missed frames in a row, not hidden
  double visibility = 0.0;  // running share of expected frames that saw it
  bool hidden = false;      // a robot hides it from the cameras that should see it
  int dribbler_robot = -1;  // robot track index it moves with, -1 none
  Eigen::Vector2d dribble_offset_R_m = Eigen::Vector2d::Zero();
  bool seen_this_step = false;
  RollingSegmentFit rolling_fit;  // feeds the deceleration estimator
};

struct RobotTrack {
  bool active = false;
  RobotFilter filter;
  TimeS t_last_seen_s = 0.0;
  double visibility = 0.0;
  bool seen_this_step = false;
};

constexpr int kMaxRobotTracks = kNumTeams * kMaxRobotId;
inline int robot_index(Team team, int id) { return static_cast<int>(team) * kMaxRobotId + id; }

struct TrackerCounters {
  std::uint64_t frames = 0;                 // camera frames accepted
  std::uint64_t steps = 0;                  // instants processed
  std::uint64_t duplicate_frames = 0;       // same camera, frame and time again (two senders)
  std::uint64_t late_frames_folded_in = 0;  // older than the newest step, re-run
  std::uint64_t late_frames_dropped = 0;    // older than the history
  std::uint64_t time_jump_resets = 0;
  std::uint64_t unknown_camera_frames = 0;  // more cameras than kMaxCameras
  std::uint64_t invalid_detections = 0;     // NaN/Inf, off-field, bad ids
  std::uint64_t duplicate_robot_detections = 0;
  std::uint64_t ball_observations_dropped = 0;  // more than a step can hold
  std::uint64_t ball_tracks_created = 0;
  std::uint64_t kicks = 0;
  std::uint64_t bounces_predicted = 0;
  std::uint64_t primary_switches = 0;
  std::uint64_t robot_reinits = 0;
};

struct TrackerData {
  TimeS t_s = -std::numeric_limits<double>::infinity();  // newest processed instant
  std::array<BallSlot, kMaxBallSlots> balls{};
  int primary = -1;
  std::uint32_t previous_primary_track = 0;
  TimeS t_last_rival_s = -std::numeric_limits<double>::infinity();  // a second ball seen beside the primary
  TimeS t_rival_unconfirmed_s = -std::numeric_limits<double>::infinity();  // seen while the primary was not
  std::uint32_t next_ball_track_id = 1;
  std::array<RobotTrack, kMaxRobotTracks> robots{};
  BallModelStraightTwoPhase ball_model;  // in use: geometry's, then learned
  BallDecelerationEstimator deceleration;
  std::optional<KickEvent> kick;
  TrackerCounters counters;
};

}  // namespace vigil
