// A deterministic juggling world for the attention-controlled stereo sensor
// (Rizzi & Koditschek 1993): white balls in free flight under gravity, and
// optionally quadratic air drag, between events that the paper's observer has
// to survive:
//   - paddle impacts: the ball's velocity jumps at one instant, as when the
//     robot bats it; the paddle's state at impact is recorded, because the
//     paper's impact model needs it;
//   - hand phases: a hand catches the ball, carries it along a smooth path
//     and throws it again (a cascade); the motion in the hand is not
//     ballistic;
//   - lost intervals (only in recorded data): nobody knows where the ball is.
//
// Frames and units: W is the world, z up, metres, seconds; B is a ball's
// centre, P the paddle's contact point. p_WB is B's position in W.
//
// The truth is exact: a flight without drag is a parabola evaluated in closed
// form; every other segment is the cubic Hermite spline through position and
// velocity knots (dense RK4 knots for drag flights, two knots for a hand
// path, the motion-capture samples for recorded data).
#pragma once

#include "vigil/stereo/cameras/camera_rig.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace vigil::sim {

/// A ball's position and velocity at one time.
struct Knot {
  double t_s = 0.0;
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();
};

enum class SegmentKind {
  kFlight,  // free flight: gravity (and drag) only
  kHand,    // carried, batted against or resting: anything but free flight
  kLost,    // no truth (a motion-capture loss): the ball is not rendered
};
const char* to_string(SegmentKind kind);

/// One piece of a ball's trajectory, valid on [t0_s, t1_s).
struct TrajectorySegment {
  SegmentKind kind = SegmentKind::kFlight;
  double t0_s = 0.0, t1_s = 0.0;
  /// When true: p(t) = p0 + v0 (t - t0) + a/2 (t - t0)^2 with (p0, v0) =
  /// knots.front() and a = a_WB. Otherwise the cubic Hermite spline through
  /// knots (at least two, strictly increasing times, spanning [t0, t1]).
  /// Ignored for kLost.
  bool analytic = false;
  Eigen::Vector3d a_WB = Eigen::Vector3d::Zero();
  std::vector<Knot> knots;
};

/// What the truth says about one ball at one time.
struct BallState {
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_WB = Eigen::Vector3d::Zero();
  bool present = false;    // false inside a kLost segment
  bool in_flight = false;  // inside a kFlight segment
};

/// A paddle bats a ball. The paddle moves along its own normal n at impact,
/// so the impact model v_after = v_before - (1 + e) ((v_before - v_WP) . n) n
/// is fully given by v_WP and the restitution e (n = v_WP / |v_WP|).
struct PaddleImpact {
  double t_s = 0.0;
  int ball = 0;
  Eigen::Vector3d p_WP = Eigen::Vector3d::Zero();  // contact point: p_WB - radius n
  Eigen::Vector3d v_WP = Eigen::Vector3d::Zero();  // paddle velocity
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();  // paddle normal, unit
  double restitution = 0.0;
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WB_before = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WB_after = Eigen::Vector3d::Zero();
};

enum class HandEventKind { kCatch, kThrow };
const char* to_string(HandEventKind kind);

/// A hand takes a ball out of flight (catch) or releases it (throw).
struct HandEvent {
  double t_s = 0.0;
  int ball = 0;
  int hand = 0;  // 0 right (+x), 1 left (-x); -1 unknown (recorded data)
  HandEventKind kind = HandEventKind::kThrow;
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();
};

/// A complete juggling world: trajectories and events. Immutable once built.
class JuggleScenario {
 public:
  JuggleScenario() = default;
  /// Segments per ball must be contiguous (each t0 equals the previous t1)
  /// and well formed; throws std::invalid_argument naming the ball and
  /// segment otherwise. Events are sorted by time.
  JuggleScenario(std::string name, double duration_s, double ball_radius_m,
                 std::vector<std::vector<TrajectorySegment>> segments, std::vector<PaddleImpact> impacts,
                 std::vector<HandEvent> hand_events);

  const std::string& name() const { return name_; }
  /// Data are produced for t in [0, duration_s]; the trajectories cover a
  /// little more on either side so that exposures at the ends are defined.
  double duration_s() const { return duration_s_; }
  double ball_radius_m() const { return ball_radius_m_; }
  int balls() const { return static_cast<int>(segments_.size()); }

  /// Truth of ball `ball` at t. Before the first segment the first one is
  /// extrapolated (a parabola) or held (a spline); after the last, likewise.
  /// At an impact time the state after the impact is returned.
  /// @pre 0 <= ball < balls()
  BallState state(int ball, double t_s) const;

  const std::vector<TrajectorySegment>& segments(int ball) const { return segments_[ball]; }
  const std::vector<PaddleImpact>& impacts() const { return impacts_; }
  const std::vector<HandEvent>& hand_events() const { return hand_events_; }

 private:
  std::string name_;
  double duration_s_ = 0.0;
  double ball_radius_m_ = 0.035;
  std::vector<std::vector<TrajectorySegment>> segments_;
  std::vector<PaddleImpact> impacts_;
  std::vector<HandEvent> hand_events_;
};

/// Evaluates one segment at t (no range check: splines hold their end knots,
/// parabolas extrapolate).
BallState evaluate_segment(const TrajectorySegment& segment, double t_s);

/// Settings of the named scenarios. Defaults give the paper's setting.
struct JuggleOptions {
  std::string name = "two";
  std::uint64_t seed = 1;
  double duration_s = 20.0;
  double ball_radius_m = 0.035;  // a juggling ball; the paper's were white
  double gravity_m_s2 = 9.81;
  /// Quadratic drag a = -k |v| v. 0 keeps the paper's gravity-only model
  /// exact; about 0.01 /m is a 70 mm, 130 g juggling ball in still air
  /// (0.5 rho Cd A / m), 0.14 /m a table-tennis ball.
  double drag_per_m = 0.0;
  /// Paddle-ball coefficient of restitution (only changes the recorded
  /// paddle velocity: the flights are planned first).
  double restitution = 0.7;
  /// Number of balls; 0 means the scenario's own (one 1, two 2, high 2,
  /// cross 2, five 5). high takes 1-3; five any odd number from 3 to 7.
  int balls = 0;
  /// Where the paddle bats (z is the impact height) and where hands hold
  /// balls in a cascade (z is the throw height). The default rig looks at
  /// this volume (juggle_rig.h).
  Eigen::Vector3d p_W_paddle{0.0, 0.0, 0.45};
  Eigen::Vector3d p_W_hands{0.0, 0.0, 0.85};
};

/// Builds a named scenario: one (one ball batted repeatedly), two (the
/// paper's two-juggle: two balls batted alternately), high (juggles so high
/// that every flight leaves both cameras' view for 0.3-0.42 s at the top),
/// cross (two balls whose images cross in camera 0 on every flight while
/// camera 1 sees them apart), five (a cascade thrown and caught by two
/// hands). The rig is needed by high and cross, whose geometry is planned
/// from what the cameras see. Throws std::invalid_argument for unknown names,
/// bad options, or a rig in which the scenario cannot happen.
JuggleScenario make_juggle_scenario(const JuggleOptions& options, const CameraRig& rig);
std::vector<std::string> juggle_scenario_names();

/// The height at which a point above (x, y) leaves the top of camera `c`'s
/// image (its centre's pixel crosses v = -0.5), searched in [z_lo, z_hi];
/// z_hi when it never leaves. Used to plan high juggles and by tests.
double view_exit_height_m(const PinholeCamera& camera, double x_m, double y_m, double z_lo_m = 0.0,
                          double z_hi_m = 10.0);

}  // namespace vigil::sim
