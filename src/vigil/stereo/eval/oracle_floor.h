#pragma once
// The oracle floor of the juggling sensor: how well any causal estimator
// could do on a ball's raw triangulations if it knew when the ball was
// caught, thrown or hit, and knew the form of its motion between those
// events. At each field it is the least-squares fit of that form to all of
// the ball's raw points up to and including the field, evaluated at the
// field: the best unbiased causal estimate (Gauss-Markov) when the raw
// errors are white and the form is the truth's. `vigil stereo-eval
// --events` reports it beside the tracker's estimate, so that a target
// below it ("estimate / raw at most 0.5") is shown infeasible by a command
// rather than asserted.
//
// The form, per axis (the model is separable: gravity acts along z only and
// nothing couples the axes):
//   - in flight a gravity parabola (z acceleration -g, x and y zero);
//   - in a hand one cubic per hold (a free acceleration a and jerk j from
//     the catch), or optionally C1-joined cubics with knots every
//     hand_knot_interval_s within the hold (a real hand is not one cubic
//     over two seconds);
//   - position and velocity continuous at every event (C1 joins); an impact
//     (a paddle) keeps the position and gives the velocity a free step.
// Parameters: the position and velocity at the first point, then (a, j)
// for each hand segment begun so far (one ongoing at the first point
// included) and a velocity step for each impact so far. Written as
// x(t) = p0 + v0 (t - t0) + integral of (t - u) acc(u) du, every join is C1
// by construction and each parameter's column is zero before its segment
// begins, so rows never change once written and the fit is updated one row
// at a time (Givens rotations of a QR factor, no normal equations: their
// squared condition number would cost the exactness the tests ask for).

#include <Eigen/Core>

#include <vector>

namespace vigil {

enum class PhaseEventKind { kThrow, kCatch, kImpact };

struct PhaseEvent {
  double t_s = 0.0;
  PhaseEventKind kind = PhaseEventKind::kThrow;
};

struct OracleFloorOptions {
  double gravity_m_s2 = 9.81;         // along -z in flight
  double hand_knot_interval_s = 0.0;  // 0: one cubic per hold
  /// A parameter is undetermined when its column's part orthogonal to the
  /// earlier columns is below this fraction of the column's norm.
  double rank_tolerance = 1e-9;
};

struct OracleFloorPoint {
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();  // the causal estimate
  /// False while the fit is rank deficient. Where the rows cannot tell a
  /// parameter yet (the first point, the first field of a hold) the
  /// estimate is then the raw point itself; where they never will (a hold
  /// with at most one field in it: its acceleration and jerk act on the
  /// later flight only as a velocity and position step, which p0 and v0
  /// already are), the estimate is the data's unique projection on the
  /// model: the raw point there would discard what the flight shows.
  bool determined = false;
  bool in_hand = false;  // the model's phase at this point
  /// Estimate variance over raw variance for white raw errors (the fit's
  /// leverage at this row; 1 where the estimate is the raw point).
  double variance_factor = 1.0;
};

struct OracleFloorSeries {
  std::vector<OracleFloorPoint> points;  // one per input point
  int parameters = 0;                    // per axis, at the last point
  /// Events that do not change the phase (a throw in flight, a catch or an
  /// impact in a hand): an event the file missed. A throw in flight and an
  /// impact in a hand are ignored; a catch in a hand begins a new hold.
  int inconsistent_events = 0;
};

/// One ball's history: its raw points raw_m at the times t_s (ascending),
/// its events (any order; those before t_s.front() only tell the phase
/// there). The phase at the first point is the one the last event at or
/// before it left; without one, the one the next event ends (a throw ends a
/// hold, a catch a flight); without any event, flight. Throws
/// std::invalid_argument when the sizes differ, the times are not ascending
/// and finite, or hand knots are under a millisecond apart.
OracleFloorSeries oracle_floor(const std::vector<PhaseEvent>& events, const std::vector<double>& t_s,
                               const std::vector<Eigen::Vector3d>& raw_m, const OracleFloorOptions& options = {});

}  // namespace vigil
