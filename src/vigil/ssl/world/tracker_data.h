// Everything the SSL tracker changes while it runs, sized at construction:
// fixed arrays, no pointers, so that a snapshot is a plain copy (the
// tracker keeps snapshots to fold late frames in) and the packet path does
// not allocate.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/filters/ball_deceleration_estimator.h"
#include "vigil/ssl/filters/ball_filter.h"
#include "vigil/ssl/filters/chip_filter.h"
#include "vigil/ssl/filters/flight_deceleration.h"
#include "vigil/ssl/filters/robot_filter.h"
#include "vigil/ssl/world/tracker_options.h"
#include "vigil/ssl/world/world_state.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>

namespace vigil {

/// The cameras' own sightings of a ball, kept to tell a chip from a ball on
/// the floor (ssl/filters/chip_fit.h). The newest kCapacity sightings, and the
/// instants at which the ball's motion last changed (kicks, bounces off
/// robots, a new hypothesis): a chip starts at one of them, and a chip's
/// first frames often fail the rolling gate more than once, so every recent
/// anchor is tried, not only the newest. Fixed size: the tracker's data is
/// copied into its history every step.
struct ChipWatch {
  struct Entry {
    TimeS t_s;
    float x_m, y_m;  // ground projection; float holds a 12 m field to 1 um
    int camera_slot;
  };
  static constexpr int kCapacity = 24;
  static constexpr int kAnchors = 3;
  std::array<Entry, kCapacity> entries{};
  int n = 0;
  std::array<TimeS, kAnchors> anchors{};  // newest first
  int n_anchors = 0;

  /// Whether some anchor is younger than watch_s at t.
  bool watching(TimeS t, double watch_s) const { return n_anchors > 0 && t - anchors[0] <= watch_s; }
  void anchor(TimeS t) {
    for (int k = kAnchors - 1; k > 0; --k) anchors[k] = anchors[k - 1];
    anchors[0] = t;
    n_anchors = std::min(n_anchors + 1, kAnchors);
  }
  void add(TimeS t, const Eigen::Vector2d& p, int camera_slot) {
    if (n == kCapacity) {  // drop the oldest
      for (int k = 1; k < kCapacity; ++k) entries[k - 1] = entries[k];
      --n;
    }
    entries[n++] = Entry{t, static_cast<float>(p.x()), static_cast<float>(p.y()), camera_slot};
  }
  void clear() {
    n = 0;
    n_anchors = 0;
  }
};

/// The primary ball's latest kick, watched for a chip with every camera's
/// sightings in reach of the kick point, whichever hypothesis they went to:
/// a chip's ground projections run away from the rolling model, so the
/// kicked hypothesis often loses them to new ones before the chip is clear.
struct KickWatch {
  bool active = false;
  std::uint32_t track_id = 0;  // the kicked hypothesis
  Eigen::Vector2d p_kick_m = Eigen::Vector2d::Zero();
  TimeS t_kick_s = 0.0;  // last seen before the kick
  ChipWatch watch;
  /// Before the chip test decides: how likely the kicked ball flies, from
  /// the two hypotheses' fits at the latest step and how often kicks have
  /// been chips (chip_stage.cc, watch_kick), and the parabola. The output
  /// is their mixture (tracker.cc, state_at); 0: the ball rolls.
  double p_chip = 0.0;
  BallisticFit tentative;
  /// The launch before the detected kick that fitted best at the last full
  /// search (chip_stage.cc, earlier_launch; NaN: none yet), and the watch's
  /// sightings then: between searches only it is fitted again.
  TimeS earlier_launch_s = std::numeric_limits<double>::quiet_NaN();
  int earlier_searched_at = 0;
};

/// How kick watches ended: how often a kick is a chip (the prior of the
/// soft decision above).
struct KickOutcomes {
  int chips = 0;
  int floor = 0;
  /// Laplace's rule, capped so that a long run of one kind does not make
  /// the other impossible.
  double chip_share() const { return std::clamp((chips + 1.0) / (chips + floor + 2.0), 0.02, 0.98); }
};

/// The ground projections a flying ball was followed by in its current hop,
/// for fit_projected_hop (ssl/filters/chip_fit.h) when the hop ends. Constant
/// size: a long hop is thinned to every other frame when it fills (all of a
/// frame's cameras kept: one camera alone determines the braking ten times
/// worse than two), so that the sightings still span the whole hop.
struct HopSightings {
  static constexpr int kCapacity = 64;  // a 0.5 s hop seen by two cameras at 60 Hz
  std::array<ChipWatch::Entry, kCapacity> entries{};
  int n = 0;
  int stride = 1;   // frames: every stride-th frame is kept
  int frames = 0;   // frames offered since the hop began
  TimeS t_last_s = -1e300;

  void add(TimeS t, const Eigen::Vector2d& p, int camera_slot) {
    if (t != t_last_s) {
      ++frames;
      t_last_s = t;
    }
    if ((frames - 1) % stride != 0) return;
    if (n == kCapacity) {
      // Keep the frames at even multiples of the stride (entries are in time order).
      int kept = 0, frame = -1;
      TimeS t_prev = -1e300;
      for (int k = 0; k < n; ++k) {
        if (entries[k].t_s != t_prev) {
          ++frame;
          t_prev = entries[k].t_s;
        }
        if (frame % 2 == 0) entries[kept++] = entries[k];
      }
      n = kept;
      stride *= 2;
      if ((frames - 1) % stride != 0) return;
      if (n == kCapacity) return;  // one frame filled it (more cameras than room): keep what is there
    }
    entries[n++] = ChipWatch::Entry{t, static_cast<float>(p.x()), static_cast<float>(p.y()), camera_slot};
  }
  void clear() { *this = HopSightings{}; }
};

/// A ball in the air, followed by the chip filter until it rolls again.
struct FlightState {
  bool active = false;
  ChipFilter filter;
  TimeS t_kick_s = 0.0;
  int missed_frames = 0;  // expected sightings missed in a row
  bool seen_this_step = false;
  int hop_counted = 0;       // the hop whose sightings are being counted
  int sightings_in_hop = 0;  // since its bounce
  bool hop_measured = false; // its bounce has fed the damping estimate
  HopFit hop_fit;            // measured centres of the current hop
  int hop_fit_hops = 0;      // the hop they belong to (filter.hops() then)
  HopSightings hop_sightings;  // ground projections of the same hop
};

/// What the chip filter's bounces show of the floor: damping measured as
/// the ratio of the speed after a bounce (the filter's estimate once the hop
/// has been seen a while) to the speed before it. Published values can be
/// wrong; these replace them once there are enough bounces.
/// The slide deceleration kicks show (chip_stage.cc, after a kick watch
/// that saw no chip): the inverse-variance mean over qualifying kicks, each
/// weighed by how well its fit determines the value.
struct SlideEstimate {
  WeightedEstimate fits;
  void add(double acc_m_s2, double sigma_m_s2) { fits.add(acc_m_s2, sigma_m_s2 * sigma_m_s2); }
  int kicks() const { return fits.count(); }  // qualifying kicks so far
  double acc_slide_m_s2() const { return fits.mean(); }
};

struct ChipDampingEstimate {
  double z_sum = 0.0, xy_first_sum = 0.0, xy_other_sum = 0.0;
  int z_n = 0, xy_first_n = 0, xy_other_n = 0;
};

struct BallSlot {
  bool active = false;
  std::uint32_t track_id = 0;
  BallFilter filter;
  double score = 0.0;
  TimeS t_appeared_s = 0.0;  // created, or (not the primary) taken to a new place by a kick
  TimeS t_last_seen_s = 0.0;
  Eigen::Vector2d p_last_seen_m = Eigen::Vector2d::Zero();  // filtered, at t_last_seen
  int seen_count = 0;
  int seen_streak = 0;
  int miss_streak = 0;      // expected-but-missed frames in a row, not hidden
  double visibility = 0.0;  // running share of expected frames that saw it
  bool hidden = false;      // a robot hides it from the cameras that should see it
  bool out_of_view = false;  // unseen where no camera covers it (off the field), since its last sighting or miss
  int dribbler_robot = -1;  // robot track index it moves with, -1 none
  Eigen::Vector2d dribble_offset_R_m = Eigen::Vector2d::Zero();
  bool seen_this_step = false;
  RollingSegmentFit rolling_fit;  // feeds the deceleration estimator
  ChipWatch chip_watch;
  FlightState flight;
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
  std::uint64_t wall_bounces = 0;         // off the boundary walls and the goals' backs
  std::uint64_t wall_hops = 0;            // of them, followed as a hop in the air
  std::uint64_t chips_detected = 0;
  std::uint64_t flights_from_heights = 0;  // flights started from a reported height
  std::uint64_t flights_restarted = 0;     // hit in the air, seen at a reported height off the flight
  std::uint64_t flights_refitted = 0;      // drifted off the ball, set right from the hop's own sightings
  std::uint64_t chip_landings = 0;        // flights handed back to the rolling filter
  std::uint64_t chip_flights_aborted = 0; // lost in the air (caught, hit, misdetected)
  std::uint64_t primary_switches = 0;
  std::uint64_t robot_reinits = 0;
};

struct TrackerData {
  TimeS t_s = -std::numeric_limits<double>::infinity();  // newest processed instant
  std::array<BallSlot, kMaxBallSlots> balls{};
  int primary = -1;
  std::uint32_t previous_primary_track = 0;
  // The last quick hand-over: when, and when the primary handed over from
  // was last seen (the ball's vanishing, as far as is known).
  TimeS t_handover_s = -std::numeric_limits<double>::infinity();
  TimeS t_ball_vanished_s = -std::numeric_limits<double>::infinity();
  TimeS t_last_rival_s = -std::numeric_limits<double>::infinity();  // a second ball seen beside the primary
  TimeS t_rival_unconfirmed_s = -std::numeric_limits<double>::infinity();  // seen while the primary was not
  std::uint32_t next_ball_track_id = 1;
  std::array<RobotTrack, kMaxRobotTracks> robots{};
  BallModelStraightTwoPhase ball_model;  // in use: geometry's, then learned
  BallModelChipFixedLoss chip_model;     // in use: geometry's, then learned
  ChipDampingEstimate chip_damping;
  SlideEstimate slide;
  FlightDecelerationEstimate flight_decel;  // from measured hops (chip_stage.cc)
  BallDecelerationEstimator deceleration;
  FieldWalls walls;  // where they stand: published, then what balls showed
  std::optional<KickEvent> kick;
  KickWatch kick_watch;
  KickOutcomes kick_outcomes;
  TrackerCounters counters;
};

}  // namespace vigil
