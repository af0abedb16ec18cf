// Real juggling from motion capture, turned into a JuggleScenario so that the
// renderer can show it to the stereo sensor.
//
// Input: a Qualisys TSV export (header lines "KEY<TAB>value...", then a
// column header "Frame Time <name> X <name> Y <name> Z ...", then one row per
// frame), millimetres, z up. Named markers (base_*) are fixed; unnamed ones
// are balls, unlabelled: a column does not follow one ball, and 0.000 0.000
// 0.000 means "not seen".
//
// Steps:
//  1. link the unlabelled sightings into tracks: gated nearest neighbour
//     against a constant-velocity prediction, one frame at a time; a track
//     survives a short loss;
//  2. give tracks ball identities: tracks that never coexist may be the same
//     ball; the fewest balls that explain all tracks are used (interval
//     colouring: a new track takes the ball that was free the longest);
//  3. split each track into flights: seeds where a local fit's acceleration
//     is gravity, grown sample by sample while a free parabola still fits,
//     so that throw and catch are found to a few samples;
//  3b. the recording against gravity: the flights' mean acceleration is
//     the recording's gravity (the shared recording's: 9.62 m/s^2, 0.5
//     degrees off its z axis); the recording is turned and scaled so that
//     it is 9.81 m/s^2 down z, and the flights are found again. Small
//     tilts only: step 3 looks for flights near gravity down z (within
//     seed_accel_tol_m_s2 an axis, about 20 degrees); a recording with
//     another axis up finds none and is left as it is;
//  4. the ball's centre: the marker is on the ball's surface and circles
//     the centre as the ball spins (marker_spin.h), so in a flight the
//     centre is the flight's fitted gravity parabola; between two flights
//     the marker's offset from it goes linearly from its value at the
//     first flight's last sample to that at the next one's first, so that
//     the path has no step at a throw or a catch (what a hand does to the
//     offset is not seen). Before that, each flight's ends are cut back to
//     where its centre-and-circle model fits (flight_end_tol_*), for the
//     marker's truth too;
//  5. the truth: cubic Hermite through the samples (velocities from local
//     slopes within a phase); gaps inside a flight are bridged (a Hermite
//     with exact end states reproduces a parabola), short gaps elsewhere
//     too, longer ones are lost (the ball is not rendered there).
//
// A mocap marker sits on the ball's surface, so a spinning ball's marker
// circles its centre (by 7-38 mm in the shared recording); step 4 gives the
// renderer the centre, as a camera sees it (MocapOptions::ball_centre).
#pragma once

#include "vigil/stereo/sim/juggle_scenario.h"
#include "vigil/stereo/sim/marker_spin.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <filesystem>
#include <string>
#include <vector>

namespace vigil::sim {

/// A Qualisys TSV export, converted to metres.
struct QualisysTsv {
  double frequency_hz = 0.0;
  std::vector<std::string> marker_names;  // "" for an unnamed marker
  std::vector<std::int64_t> frame;
  std::vector<double> t_s;
  /// p_W[f][m]: marker m in frame f, NaN when not seen.
  std::vector<std::vector<Eigen::Vector3d>> p_W;
};

struct QualisysReadResult {
  QualisysTsv data;
  std::string error;  // empty when the file was read completely
  bool ok() const { return error.empty(); }
};

/// Reads a TSV export. Errors name the file, the line and what was wrong.
QualisysReadResult read_qualisys_tsv(const std::filesystem::path& path);

struct MocapOptions {
  /// Linking: a sighting joins a track when within gate_m of the track's
  /// constant-velocity prediction, plus a_gate/2 dt^2 for dt since it was
  /// last seen (a hand can accelerate a ball that much).
  double gate_m = 0.05;
  double gate_accel_m_s2 = 30.0;
  /// A track not seen for longer than this ends.
  double max_track_gap_s = 0.15;
  /// Flight seeds: local fits over +-seed_window_s whose acceleration is
  /// within seed_accel_tol of gravity, for at least min_seed_s.
  double seed_window_s = 0.05;
  double seed_accel_tol_m_s2 = 3.5;
  double min_seed_s = 0.1;
  /// A flight grows while the parabola through its last (first)
  /// grow_window samples predicts the next (previous) sample within
  /// grow_tol_m; three misses in a row stop it. In the shared recording
  /// such predictions miss by under 2 mm in flight and by 5-80 mm a few
  /// samples into a hand phase.
  int grow_window = 45;
  double grow_tol_m = 0.006;
  double min_flight_s = 0.2;
  double gravity_m_s2 = 9.81;
  /// Gaps outside flights up to this long are bridged, longer ones lost.
  double max_bridge_s = 0.1;
  /// Step 3b: turn and scale the recording so that its flights fall at
  /// gravity_m_s2 down z.
  bool calibrate_gravity = true;
  /// ... from at least this many flights this long.
  int calibration_min_flights = 3;
  double calibration_min_flight_s = 0.5;
  /// Step 4: the truth is the ball's centre; false: the marker itself.
  bool ball_centre = true;
  MarkerSpinOptions spin;
  /// The spin fit leaves out this much of each end of a flight (which the
  /// steps above place to a few samples).
  double spin_fit_trim_s = 0.03;
  /// A flight's end samples that its fitted centre and circle miss by
  /// more than max(flight_end_tol_sigmas x the fit's rms, flight_end_tol_m)
  /// are the hand's: the flight ends before them.
  double flight_end_tol_sigmas = 3.0;
  double flight_end_tol_m = 0.001;
};

/// One linked track: sightings of one ball, in time order.
struct MocapTrack {
  int ball = -1;
  std::vector<double> t_s;
  std::vector<Eigen::Vector3d> p_W;
};

/// One free flight found in a track.
struct MocapFlight {
  int ball = 0, track = 0;
  double t0_s = 0.0, t1_s = 0.0;  // first and last sample in flight
  /// False when the flight starts (ends) within a few samples of its track's
  /// start (end): the throw (catch) itself was not seen.
  bool start_seen = true, end_seen = true;
  int samples = 0;
  /// The marker's fitted free parabola p(t) = p0 + v0 (t - t0) + a/2 (t -
  /// t0)^2 (a: the flight's own acceleration; apex_z_m and the residuals
  /// are this parabola's). The ball's centre is spin's.
  Eigen::Vector3d p0_W = Eigen::Vector3d::Zero(), v0_W = Eigen::Vector3d::Zero(), a_W = Eigen::Vector3d::Zero();
  double rms_residual_m = 0.0, max_residual_m = 0.0;
  double apex_z_m = 0.0;
  /// The marker's circle about the ball's centre, and the centre's gravity
  /// parabola (marker_spin.h).
  MarkerSpinFit spin;
};

/// A time without sightings of a ball, between two of its samples (or from
/// the start of the recording to its first).
struct MocapGap {
  int ball = 0;
  double t0_s = 0.0, t1_s = 0.0;  // last sample before, first after
  bool in_flight = false;         // both ends in one flight
  bool bridged = false;           // the truth interpolates across it
};

struct MocapJuggling {
  double frequency_hz = 0.0;
  double duration_s = 0.0;
  std::int64_t frames = 0;
  int ball_markers = 0;                   // unnamed columns
  std::vector<std::string> fixed_markers;  // named ones
  std::int64_t sightings = 0;             // ball samples in all frames
  std::int64_t frames_without_ball = 0;
  int max_balls_in_a_frame = 0;
  std::vector<MocapTrack> tracks;
  int balls = 0;
  std::vector<MocapFlight> flights;
  std::vector<MocapGap> gaps;  // only gaps longer than 1.5 frames
  Eigen::AlignedBox3d ball_box_W;  // every ball sighting
  /// Step 3b: the flights' acceleration in the recording's own axes (zero
  /// without flights of calibration_min_flight_s or more), and the turn and
  /// scale applied to the recording (tracks, flights and box are in the
  /// calibrated frame).
  Eigen::Vector3d gravity_found_W = Eigen::Vector3d::Zero();
  int gravity_flights = 0;  // the flights it is the mean of
  Eigen::Quaterniond levelled = Eigen::Quaterniond::Identity();
  double scale = 1.0;
};

/// Steps 1-3b above, the flights' spin fits and their ends cut where the fit
/// stops (step 4's first half). Throws std::invalid_argument for bad options.
MocapJuggling analyse_mocap_juggling(const QualisysTsv& data, const MocapOptions& options = {});

/// Steps 4 and 5: the truth as a scenario named "mocap" over [0, duration_s] of the
/// recording (time 0 is the recording's), with one hand event per seen throw
/// and catch (hand -1). Balls are absent before their first sighting, after
/// their last and in unbridged gaps.
JuggleScenario mocap_scenario(const MocapJuggling& mocap, const MocapOptions& options, double ball_radius_m,
                              double duration_s = 0.0 /* 0: the whole recording */);

/// A few lines for the user: balls, tracks, flights (duration, apex,
/// fitted gravity), losses.
std::string describe(const MocapJuggling& mocap);

}  // namespace vigil::sim
