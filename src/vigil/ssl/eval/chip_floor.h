#pragma once
// The oracle floor of a chip seen at its ground projections: how well any
// causal estimator could know a flying ball's position from what
// SSL-Vision reports of it (each camera's ground projection, filters/
// ground_projection.h) if it knew exactly when and where each flight began
// and that it was a flight. At each instant in a flight it is the maximum-
// likelihood fit of the flight's parabola (gravity, and the simulator's
// constant braking in the air) to the flight's sightings up to and
// including that instant, started from the true launch point, evaluated at
// the instant (fit_ballistic, ssl/filters/chip_fit.h) and scored, as vigil eval
// scores the tracker, by its distance in the field plane. `vigil experiment
// chip-floor` runs it beside the tracker on a capture with ground truth,
// so that an accuracy target on flying balls can be shown infeasible by a
// command rather than asserted.
//
// One camera that a chip flies towards or away from sees only a
// combination of the upward speed and the speed along its ray for the
// first ~10 frames; the plain maximum-likelihood fit is then metres off
// (its error is the ambiguity, not noise). The floor therefore also knows
// the kicker: a prior on the launch elevation with the mean and spread of
// the flights' own true angles (the tracker's is a fixed 45 +- 15 deg). It
// is not a strict bound (an estimator could know more about the kicks, and
// a MAP fit is not the mean-square optimum), but what an estimator that
// knew when, where and how steeply each flight began would reach from
// these sightings. Before a flight has three
// sightings the fit is not determined and the oracle abstains; the
// summary's "capture with the floor" then keeps the tracker's own error.
//
// Flights come from the truth (ssl-wire captures' sim_ball.csv): the ball
// leaves the floor (z above floor_z_m) moving up at min_launch_vz_m_s or
// faster, and flies until it is back at the floor. The launch instant and
// point are those of the first airborne truth row run back along its
// parabola to the floor; a bounce between two rows ends one flight and
// starts the next, and a hit in the air (the horizontal velocity jumping)
// ends it. Sightings are each camera's ball detection nearest
// the truth's ground projection through that camera (within
// association_radius_m): oracle association, no false balls.

#include "vigil/ssl/eval/ground_truth.h"
#include "vigil/ssl/pipeline/log_replay.h"
#include "vigil/ssl/world/tracker_options.h"

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace vigil {

struct ChipFloorOptions {
  double gravity_m_s2 = 9.81;
  double plane_z_m = 0.0215;  // vision's projection plane: the ball radius
  /// The constant horizontal braking in the air (grSim: about 0.45 m/s^2,
  /// what the tracker measures on chips_proj's hops: 0.49 +- 0.07).
  double flight_braking_m_s2 = 0.45;
  double measurement_sigma_m = 0.003;
  /// How well the oracle knows the launch point (1-sigma per axis).
  double launch_sigma_m = 0.001;
  double floor_z_m = 0.025;            // truth z at or below: on the floor
  double min_launch_vz_m_s = 0.8;      // slower hops are not flights here
  double association_radius_m = 0.3;   // sighting to the truth's projection
  /// A jump of the truth's horizontal velocity between two rows by more
  /// than this ends a flight (a hit in the air; the braking changes it by
  /// under 0.01 m/s a frame).
  double deflection_m_s = 0.2;
  double match_tolerance_s = 0.002;    // camera frame to truth row
  int max_frames_binned = 30;          // frames since launch, binned one by one up to this
  /// A prior on the launch elevation (ChipFitOptions::elevation_prior_deg).
  /// A negative sigma: the mean and spread of the flights' own true launch
  /// angles (an oracle's knowledge of the kicker); 0: no prior, the plain
  /// maximum-likelihood fit, which one camera leaves metres off along its
  /// ray in a flight's first frames.
  double elevation_prior_deg = 45.0;
  double elevation_sigma_deg = -1.0;
  /// The prior's mean is each flight's own true launch angle (sigma: as
  /// given, 1 degree when negative): an oracle that knows every kick.
  bool elevation_per_flight = false;
};

/// One instant in a flight.
struct ChipFloorInstant {
  double t_s = 0.0;
  int flight = 0;                // index into ChipFloorResult::flights
  int frames_since_launch = 0;   // truth rows since the launch, 1 = the first airborne
  int sightings = 0;             // the flight's sightings up to this instant
  bool determined = false;       // the fit had three sightings and converged
  double floor_error_m = 0.0;    // in the field plane, when determined
  /// The tracker's primary ball, in the field plane: the RMS over the
  /// capture instants at this truth row (unsynchronised cameras give a row
  /// several; NaN: no ball at any of them).
  double tracker_error_m = 0.0;
  int tracker_instants = 0;      // those instants with a ball
  long truth_row = -1;           // the truth row it stands for
};

struct ChipFlight {
  double t_launch_s = 0.0;
  Eigen::Vector3d p_launch_m = Eigen::Vector3d::Zero();
  double launch_vz_m_s = 0.0;
  double launch_elevation_deg = 0.0;
  /// The first truth row after the launch that is not on the floor (truth
  /// rows: GroundTruth::balls), and how many rows from it the flight lasts.
  std::size_t first_row = 0;
  int instants = 0;
  /// The row that ends it: back on the floor, the next flight's first (a
  /// bounce between two rows), a hit in the air, or the truth's last row.
  double t_end_s = 0.0;
};

struct ChipFloorResult {
  std::vector<ChipFlight> flights;
  /// Every truth instant in a flight, except those just after a placement
  /// (left out as by vigil eval's "without placements" row).
  std::vector<ChipFloorInstant> instants;
  /// The capture instants as vigil eval counts them (one per t_capture
  /// with a truth row and a ball, not after a placement), and the sum of
  /// the tracker's squared errors over them.
  std::size_t capture_instants = 0;
  double capture_tracker_sq_m2 = 0.0;
  /// The same instants' errors with their truth rows (for the medians).
  std::vector<std::pair<long, double>> capture_tracker_errors;
  std::size_t sightings = 0, unmatched_frames = 0;
  double elevation_prior_deg = 0.0, elevation_sigma_deg = 0.0;  // the prior used (sigma 0: none)
};

/// Finds the flights in the truth and fits the floor at each of their
/// instants; runs the tracker (options) over the same inputs for its errors.
ChipFloorResult chip_floor(const VisionInputs& inputs, const GroundTruth& truth, const TrackerOptions& options,
                           const ChipFloorOptions& o = {});

/// The flights found in truth rows alone (exposed for tests).
std::vector<ChipFlight> find_flights(const GroundTruth& truth, const ChipFloorOptions& o = {});

/// Per frames-since-launch bins (1 .. max_frames_binned, then "later"): the
/// instants, the floor's RMSE where determined and the tracker's RMSE on the
/// same instants; then the totals and the capture's RMSE with the floor in
/// place of the tracker in flight.
std::string format_chip_floor(const ChipFloorResult& r, const ChipFloorOptions& o = {});

}  // namespace vigil
