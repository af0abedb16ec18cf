// Every tunable of the SSL tracker, with its default, unit and reason, in
// one place. These are the tracker's "model": constant while it runs.
#pragma once

#include "vigil/ssl/association/camera_registry.h"
#include "vigil/ssl/association/joiner.h"
#include "vigil/ssl/filters/ball_deceleration_estimator.h"
#include "vigil/ssl/filters/ball_filter.h"
#include "vigil/ssl/filters/chip_filter.h"
#include "vigil/ssl/filters/chip_fit.h"
#include "vigil/ssl/filters/robot_filter.h"
#include "vigil/ssl/world/ball_robot_contact.h"
#include "vigil/ssl/world/ball_wall_contact.h"

#include <string>

namespace vigil {

constexpr int kMaxBallSlots = 8;

/// Ball hypotheses (paper 001, section 4.2: slots with scores).
struct BallHypothesesOptions {
  double initial_score = 0.2;       // a new candidate starts unconvincing
  double seen_gain = 0.3;           // score += gain * (1 - score) when seen
  double miss_penalty = 0.02;       // per expected-but-missed camera frame
  double hidden_penalty_factor = 0.2; // a ball hidden by a robot loses score 5x slower
  double out_of_view_penalty_factor = 0.25;  // per camera frame, for a ball no camera covers
  double switch_margin = 0.15;      // hysteresis: a rival must beat the primary by this
  int min_seen_to_become_primary = 3;
  /// Fast hand-over (a ball that was moved by hand): the primary has missed
  /// this many expected frames in a row while not hidden, and the rival was
  /// seen in as many; bursts of false balls while the real ball is seen
  /// never qualify.
  int handover_miss_streak = 3;
  double handover_min_score = 0.6;
  /// A primary that came by a quick hand-over and vanished within this
  /// long of it was a guess (a false ball seen just as the ball was moved):
  /// a rival that appeared after the ball itself vanished is then as fresh
  /// as if the guess had not been made.
  double provisional_handover_s = 0.5;
  /// A rival first seen up to this long before the primary's last sighting
  /// still counts as appearing after it vanished (cameras that are not
  /// synchronised).
  double handover_overlap_s = 0.02;
  /// A primary that vanished in play (inside the field lines by at least
  /// in_play_margin_m, and in some camera's view) was hidden or lost
  /// mid-play, not taken away to be placed: the referee places a ball
  /// that left the field. A rival it could not have reached since its
  /// last sighting (farther than the kick reach, max_speed times the time
  /// unseen, plus unreachable_margin_m: the filtered last sighting of a
  /// ball kicked just then lags the ball) is then no heir, until the
  /// primary has been unseen for unreachable_handover_s (a ball picked up
  /// by hand in play). 0: off.
  double unreachable_handover_s = 1.0;
  double in_play_margin_m = 0.3;
  double unreachable_margin_m = 1.0;
  double gate_chi2 = 16.0;          // NIS gate for a normal update: chi-squared, 2 dof, p = 0.9997
  /// A ball seen within reach of a hypothesis but outside the gate was kicked
  /// or bounced: reach = max_speed * time since last seen + this margin.
  double kick_reach_margin_m = 0.05;
  /// A sighting outside the gate of a ball rolling faster than
  /// manoeuvre_gate_min_speed_m_s, but inside the gate of its prediction
  /// widened as the filter's manoeuvre re-update widens it
  /// (BallFilter::manoeuvre_innovation), is the ball off its line by more
  /// than the model allows, not a kick: the re-update follows it and the
  /// velocity is kept. Without it a tight filter (ball_filter.accel_sigma
  /// 0.05) declared kicks on noise and on a wrong slide-to-roll switch and
  /// restarted the velocity from a guess (every other default as now, off
  /// -> on: vanish_b05 5.83 -> 5.36 mm, chips_noproj 2.74 -> 2.68,
  /// chips_proj 18.77 -> 18.33 with the chip watch it starts; 19.05 without
  /// that watch).
  bool manoeuvre_gate = true;
  double manoeuvre_gate_min_speed_m_s = 0.3;
  /// Speed assumed for a kick seen only after a gap of lost frames, within
  /// what the distance moved allows (SSL passes: 1-6.5 m/s).
  double typical_kick_speed_m_s = 3.0;
  double max_unseen_s = 2.0;        // the primary, predicted longer than this: dropped
  double candidate_max_unseen_s = 0.3;  // any other hypothesis
  double merge_distance_m = 0.03;   // two hypotheses this close are one ball
  /// No second ball seen beside the primary for this long: a ball appearing
  /// elsewhere as the primary vanishes is the ball, moved.
  double single_ball_window_s = 2.0;
};

/// A flight that drifted off its ball is set right from its current hop's
/// own sightings (chip_stage.cc, refit_drifted_flight).
struct RefitOptions {
  bool enabled = true;
  /// This frame's sightings within this distance of the flight's projection
  /// (per camera) count as the ball's, gate or not.
  double radius_m = 0.3;
  /// The hop must have been seen this often (sightings, all cameras).
  int min_hop_sightings = 6;
};

/// Chip kicks: a flying ball, seen at its ground projections, is detected
/// by a batch fit of its sightings after a kick and then followed in 3D.
struct ChipOptions {
  bool enabled = true;
  /// Sightings are watched for a chip this long after a kick (or a new
  /// hypothesis, or a bounce off a robot): a chip shows within a few frames.
  double watch_s = 0.4;
  ChipDetectOptions detect;
  ChipFilterOptions filter;
  /// NIS gate of one camera's sighting against the flying ball (2 dof).
  double gate_chi2 = 16.0;
  /// Expected sightings missed in a row before the flight is given up (the
  /// ball was caught or hit a robot in the air): the rolling filter takes
  /// over from the last sighting.
  int max_missed_frames = 3;
  /// Replace the published bounce damping by what the bounces show, after
  /// this many measured bounces (0: never).
  int learn_damping_after = 3;
  /// Sightings of a hop before its bounce is measured: fewer leave the
  /// estimate at the model's own prediction.
  int damping_sightings = 6;
  /// Replace the published acc_slide by what kicks show, after this many
  /// kicks seen from their first frames (0: never). The sightings of a kick
  /// watch that found no chip are fitted with the two-phase model.
  int learn_slide_after = 5;
  /// A kick counts only if its fit determines the slide deceleration to
  /// this 1-sigma (m/s^2; ssl/filters/chip_fit.h, SlideFit), and then by the
  /// inverse of its variance: a slide seen for a frame or two leaves the
  /// fit's chi2 flat over several m/s^2, and its minimum is noise. (A
  /// three-frame slide still reaches about 1.3 m/s^2 and counts, for
  /// little: chip_stage_test's short kicks move the value by 0.05 at most.)
  double learn_slide_max_sigma_m_s2 = 2.0;
  /// Set the chip filter's horizontal deceleration in flight, and its
  /// process noise, from what this many hops show, 0: never
  /// (ssl/filters/flight_deceleration.h): hops of measured flights (a source
  /// that reports heights), and hops followed by ground projections alone
  /// (ssl/filters/chip_fit.h, fit_projected_hop: chips_proj learns 0.49 +- 0.07
  /// m/s^2 from 26 hops, truth 0.45; when first added, 36.36 -> 29.25 mm).
  /// Each hop counts by how well it determines the value; the process noise
  /// becomes what the hops leave unexplained, never more than
  /// chips.filter.accel_sigma_m_s2.
  int learn_flight_decel_after = 3;
  /// A chip that has hopped to rest on the floor rolls when the rolling
  /// filter takes it back: the floor's grip at each bounce has matched its
  /// spin to its speed, so there is no slide phase braking it at acc_slide
  /// (grSim's truth rolls at acc_roll, -0.7 m/s^2, from the first frames
  /// after the last hop). false: it slides from its landing speed, as after
  /// a kick. (true: chips_noproj 2.67 -> 2.52 mm, median 1.89 -> 1.85, and
  /// chips_proj 37.39 -> 37.05 mm; but clean 0.66 -> 0.86 mm: a robot
  /// drives into a ball just landed, which the contact model does not see,
  /// and the wrong slide happened to trip the manoeuvre re-update there; off
  /// by default until robot-driven contacts are modelled.)
  bool landed_ball_rolls = false;
  /// A prior on a chip's launch elevation (ssl/filters/chip_fit.h,
  /// ChipFitOptions): mean and 1-sigma, degrees; sigma 0: none. Wide: the
  /// captures' chips leave at 27 to 55 degrees, the simulator's at 29 to 57.
  /// (15: chips_proj 29.25 -> 27.37 mm; the simulated chips scenario, seeds
  /// 7 / 3 / 11: 30.43 -> 30.45, 13.27 -> 13.33, 40.37 -> 37.08 mm. 10
  /// helps chips_proj more, 26.47, but costs seed 7 1.3 mm.)
  double elevation_prior_deg = 45.0;
  double elevation_sigma_deg = 15.0;
  /// Until the chip test decides, the kicked ball's output is the mixture
  /// of the rolling estimate and the parabola, weighted by how likely a
  /// chip is (tracker_data.h, KickWatch::p_chip). false: the rolling
  /// estimate alone.
  bool soft_decision = true;
  /// The chi2 gain of the parabola over the floor that counts as even odds
  /// (before the prior): the parabola has more freedom, and the fits' chi2
  /// are not exact likelihoods.
  double soft_gain_offset = 5.0;
  /// The soft decision starts from this many sightings of the kick, before
  /// the chip test may decide (chips.detect.min_sightings_launched): a
  /// chip's first frames, where the rolling estimate is furthest off (its
  /// ground projection runs ahead, the ball is in the air), get the
  /// parabola in proportion to the share of kicks that were chips.
  /// (3 against 5: chips_proj 20.17 -> 19.52 mm; fewer cannot fit the
  /// parabola's three launch speeds.)
  int soft_min_sightings = 3;
  /// A kick seen late (a chip towards a camera: its projection barely
  /// changes speed) may have left from up to this long (s) before the
  /// frame the kick was detected in: each earlier frame of the kicked
  /// ball's sightings is tried as the launch (chip_stage.cc,
  /// earlier_launch). 0: only the detected launch. Off by default for its
  /// cost: at 0.12 chips_proj 18.71 -> 18.28 mm (one chip recognised 7
  /// frames after its launch instead of never in 0.25 s), but the tracker's
  /// work per camera packet +6-8 % on the match (vigil_bench
  /// TrackerPerPacket, both builds alternately in one script: 3.48 / 3.55
  /// against 3.22 / 3.29 us): a kick's watch fits a parabola from each
  /// earlier frame every third sighting.
  double kick_lookback_s = 0.0;
  RefitOptions refit;
  /// A source that reports heights: a sighting this far above the floor
  /// contact height starts a flight at once (no chip test: the height is
  /// measured), followed in 3D by the chip filter until it rolls again.
  double reported_lift_m = 0.01;
  /// A second kick of the primary this soon (s) after the first keeps the
  /// first one's kick watch (its launch point), the second becoming an
  /// anchor of it: the rolling filter chasing a chip's ground projection
  /// sees a kick there within a few frames. 0: every kick starts its own
  /// watch. (0.25 against 0, with the projected hops' braking learned:
  /// chips_proj 33.52 -> 29.25 mm; the simulated match 65.20 -> 65.18. It
  /// was off while slides learned from kicks that hardly determine them
  /// moved the match's slide deceleration.)
  double keep_first_kick_s = 0.25;
  /// The chip test of a hypothesis' own sightings since an anchor (a kick,
  /// a bounce off a robot) passes its parabola through where the ball was
  /// last seen before it, if within chips.detect.max_launch_gap_s: one
  /// camera alone then pins the launch down far better than with the
  /// height prior alone. (chips_proj 37.38 -> 35.88 mm, but the simulated
  /// chips 30.98 -> 31.72 mm: a one-camera flight drifts along the ray
  /// and is lost at its first bounce; off by default.)
  bool launch_from_anchor = false;
};

struct RobotTrackingOptions {
  double gate_distance_m = 0.5;     // further than this from the track: a new robot (re-init)
  double timeout_s = 1.0;           // unseen this long: removed
};

struct TrackerOptions {
  CameraRegistryOptions cameras;
  JoinerOptions joiner;
  BallFilterOptions ball_filter;
  RobotFilterOptions robot_filter;
  BallHypothesesOptions balls;
  RobotTrackingOptions robots;
  ContactOptions contact;
  WallOptions walls;
  ChipOptions chips;
  DecelerationEstimatorOptions deceleration;
  bool learn_deceleration = true;    // replace acc_roll by what the ball does
  /// Frames of one instant are grouped when their t_capture differ by less.
  double same_instant_tolerance_s = 0.002;
  /// Late frames up to this old are folded in by re-running the steps after
  /// them; older ones are counted and dropped.
  double history_s = 0.2;
  /// t_capture jumping back or forward by more than this resets the tracker
  /// (vision restarted, log spliced).
  double max_time_jump_s = 2.0;

  /// Checks ranges; on failure says which option, its value and the rule.
  bool IsValid(std::string* error) const;

  /// How far a ball unseen for unseen_s may be from where it was last seen
  /// after a kick or a hit: no kick is faster than max_speed.
  double kick_reach_m(double unseen_s) const {
    return ball_filter.max_speed_m_s * unseen_s + balls.kick_reach_margin_m;
  }
};

/// Calls v(name, value&) for every option, with the dotted name used in
/// config files and printouts ("ball_filter.measurement_sigma_m"). The one
/// list of names: the config reader and the startup printout both use it.
template <typename Visitor>
void visit_options(TrackerOptions& o, Visitor&& v) {
  v("cameras.max_confidence", o.cameras.max_confidence);
  v("cameras.alpha_per_m", o.cameras.alpha_per_m);
  v("cameras.assumed_height_m", o.cameras.assumed_height_m);
  v("cameras.coverage_margin_m", o.cameras.coverage_margin_m);
  v("cameras.min_detections_for_coverage", o.cameras.min_detections_for_coverage);
  v("cameras.inactive_after_s", o.cameras.inactive_after_s);
  v("joiner.ball_join_radius_m", o.joiner.ball_join_radius_m);
  v("joiner.robot_join_radius_m", o.joiner.robot_join_radius_m);
  v("joiner.fuse", o.joiner.fuse);
  v("ball_filter.measurement_sigma_m", o.ball_filter.measurement_sigma_m);
  v("ball_filter.accel_sigma_m_s2", o.ball_filter.accel_sigma_m_s2);
  v("ball_filter.full_noise_speed_m_s", o.ball_filter.full_noise_speed_m_s);
  v("ball_filter.init_velocity_sigma_m_s", o.ball_filter.init_velocity_sigma_m_s);
  v("ball_filter.max_speed_m_s", o.ball_filter.max_speed_m_s);
  v("ball_filter.max_noise_scale", o.ball_filter.max_noise_scale);
  v("ball_filter.manoeuvre_nis", o.ball_filter.manoeuvre_nis);
  v("ball_filter.manoeuvre_accel_sigma_m_s2", o.ball_filter.manoeuvre_accel_sigma_m_s2);
  v("ball_filter.manoeuvre_max_gap_s", o.ball_filter.manoeuvre_max_gap_s);
  v("ball_filter.gap_accel_sigma_m_s2", o.ball_filter.gap_accel_sigma_m_s2);
  v("ball_filter.gap_min_s", o.ball_filter.gap_min_s);
  v("chips.enabled", o.chips.enabled);
  v("chips.watch_s", o.chips.watch_s);
  v("chips.reported_lift_m", o.chips.reported_lift_m);
  v("chips.keep_first_kick_s", o.chips.keep_first_kick_s);
  v("chips.launch_from_anchor", o.chips.launch_from_anchor);
  v("chips.gate_chi2", o.chips.gate_chi2);
  v("chips.max_missed_frames", o.chips.max_missed_frames);
  v("chips.learn_damping_after", o.chips.learn_damping_after);
  v("chips.damping_sightings", o.chips.damping_sightings);
  v("chips.learn_slide_after", o.chips.learn_slide_after);
  v("chips.learn_slide_max_sigma_m_s2", o.chips.learn_slide_max_sigma_m_s2);
  v("chips.learn_flight_decel_after", o.chips.learn_flight_decel_after);
  v("chips.landed_ball_rolls", o.chips.landed_ball_rolls);
  v("chips.elevation_prior_deg", o.chips.elevation_prior_deg);
  v("chips.elevation_sigma_deg", o.chips.elevation_sigma_deg);
  v("chips.soft_decision", o.chips.soft_decision);
  v("chips.soft_gain_offset", o.chips.soft_gain_offset);
  v("chips.soft_min_sightings", o.chips.soft_min_sightings);
  v("chips.kick_lookback_s", o.chips.kick_lookback_s);
  v("chips.refit.enabled", o.chips.refit.enabled);
  v("chips.refit.radius_m", o.chips.refit.radius_m);
  v("chips.refit.min_hop_sightings", o.chips.refit.min_hop_sightings);
  v("chips.detect.min_sightings", o.chips.detect.min_sightings);
  v("chips.detect.min_sightings_launched", o.chips.detect.min_sightings_launched);
  v("chips.detect.kicked_floor", o.chips.detect.kicked_floor);
  v("chips.detect.slide_sigma_m_s2", o.chips.detect.slide_sigma_m_s2);
  v("chips.detect.max_launch_gap_s", o.chips.detect.max_launch_gap_s);
  v("chips.detect.min_vz_sigmas_launched", o.chips.detect.min_vz_sigmas_launched);
  v("chips.detect.min_span_s", o.chips.detect.min_span_s);
  v("chips.detect.min_vz_m_s", o.chips.detect.min_vz_m_s);
  v("chips.detect.min_vz_sigmas", o.chips.detect.min_vz_sigmas);
  v("chips.detect.min_chi2_gain", o.chips.detect.min_chi2_gain);
  v("chips.detect.max_chi2_per_dof", o.chips.detect.max_chi2_per_dof);
  v("chips.filter.accel_sigma_m_s2", o.chips.filter.accel_sigma_m_s2);
  v("chips.filter.measurement_sigma_m", o.chips.filter.measurement_sigma_m);
  v("chips.filter.point_sigma_m", o.chips.filter.point_sigma_m);
  v("chips.filter.drag_per_m", o.chips.filter.drag_per_m);
  v("chips.filter.horizontal_decel_m_s2", o.chips.filter.horizontal_decel_m_s2);
  v("chips.filter.bounce_velocity_sigma_m_s", o.chips.filter.bounce_velocity_sigma_m_s);
  v("chips.filter.min_hop_height_m", o.chips.filter.min_hop_height_m);
  v("robot_filter.position_sigma_m", o.robot_filter.position_sigma_m);
  v("robot_filter.orientation_sigma_rad", o.robot_filter.orientation_sigma_rad);
  v("robot_filter.accel_sigma_m_s2", o.robot_filter.accel_sigma_m_s2);
  v("robot_filter.angular_accel_sigma_rad_s2", o.robot_filter.angular_accel_sigma_rad_s2);
  v("robot_filter.max_speed_m_s", o.robot_filter.max_speed_m_s);
  v("robot_filter.max_noise_scale", o.robot_filter.max_noise_scale);
  v("robot_filter.manoeuvre_nis", o.robot_filter.manoeuvre_nis);
  v("robot_filter.manoeuvre_accel_sigma_m_s2", o.robot_filter.manoeuvre_accel_sigma_m_s2);
  v("robot_filter.manoeuvre_angular_accel_sigma_rad_s2", o.robot_filter.manoeuvre_angular_accel_sigma_rad_s2);
  v("robot_filter.manoeuvre_max_gap_s", o.robot_filter.manoeuvre_max_gap_s);
  v("balls.initial_score", o.balls.initial_score);
  v("balls.seen_gain", o.balls.seen_gain);
  v("balls.miss_penalty", o.balls.miss_penalty);
  v("balls.hidden_penalty_factor", o.balls.hidden_penalty_factor);
  v("balls.out_of_view_penalty_factor", o.balls.out_of_view_penalty_factor);
  v("balls.switch_margin", o.balls.switch_margin);
  v("balls.min_seen_to_become_primary", o.balls.min_seen_to_become_primary);
  v("balls.handover_miss_streak", o.balls.handover_miss_streak);
  v("balls.provisional_handover_s", o.balls.provisional_handover_s);
  v("balls.handover_overlap_s", o.balls.handover_overlap_s);
  v("balls.unreachable_handover_s", o.balls.unreachable_handover_s);
  v("balls.in_play_margin_m", o.balls.in_play_margin_m);
  v("balls.unreachable_margin_m", o.balls.unreachable_margin_m);
  v("balls.handover_min_score", o.balls.handover_min_score);
  v("balls.gate_chi2", o.balls.gate_chi2);
  v("balls.kick_reach_margin_m", o.balls.kick_reach_margin_m);
  v("balls.manoeuvre_gate", o.balls.manoeuvre_gate);
  v("balls.manoeuvre_gate_min_speed_m_s", o.balls.manoeuvre_gate_min_speed_m_s);
  v("balls.typical_kick_speed_m_s", o.balls.typical_kick_speed_m_s);
  v("balls.max_unseen_s", o.balls.max_unseen_s);
  v("balls.candidate_max_unseen_s", o.balls.candidate_max_unseen_s);
  v("balls.merge_distance_m", o.balls.merge_distance_m);
  v("balls.single_ball_window_s", o.balls.single_ball_window_s);
  v("robots.gate_distance_m", o.robots.gate_distance_m);
  v("robots.timeout_s", o.robots.timeout_s);
  v("contact.robot_radius_m", o.contact.robot_radius_m);
  v("contact.restitution", o.contact.restitution);
  v("contact.tangential_keep", o.contact.tangential_keep);
  v("walls.enabled", o.walls.enabled);
  v("walls.restitution", o.walls.restitution);
  v("walls.tangential_keep", o.walls.tangential_keep);
  v("walls.hop_per_speed", o.walls.hop_per_speed);
  v("walls.restitution_sigma", o.walls.restitution_sigma);
  v("walls.tangential_keep_sigma", o.walls.tangential_keep_sigma);
  v("walls.hop_sigma", o.walls.hop_sigma);
  v("walls.min_hop_height_m", o.walls.min_hop_height_m);
  v("walls.min_normal_speed_m_s", o.walls.min_normal_speed_m_s);
  v("walls.min_shortfall_m", o.walls.min_shortfall_m);
  v("walls.frontier_reach_m", o.walls.frontier_reach_m);
  v("learn_deceleration", o.learn_deceleration);
  v("same_instant_tolerance_s", o.same_instant_tolerance_s);
  v("history_s", o.history_s);
  v("max_time_jump_s", o.max_time_jump_s);
}

}  // namespace vigil
