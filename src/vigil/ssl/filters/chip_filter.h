// Kalman filter for a chipped ball in the air, seen by SSL-Vision only at its
// ground projections (ssl/filters/ground_projection.h).
//
// State x = [p (3), v (3)], field frame, z up (the height of the ball's
// centre), SI. Started from a batch fit (ssl/filters/chip_fit.h) once the
// sightings show a chip.
// Process model: free flight under gravity, integrated exactly
//   p <- p + v dt + g dt^2 / 2,  v <- v + g dt,  F = [I dt*I; 0 I],
// plus white acceleration noise for spin and drag (and, optionally, a
// constant horizontal deceleration and quadratic drag). When the centre comes
// down to the floor contact height the ball bounces: the vertical speed is
// reversed and kept by damping_z, the horizontal speed by damping_xy (first
// hop / later hops): SSL_BallModelChipFixedLoss. The Jacobian of the bounce
// carries the covariance through it, plus noise for the model's error.
// A hop lower than min_hop_height_m ends the flight: the ball rolls, and
// the tracker hands it back to the rolling filter (landed()).
// Measurement model: one camera's ground projection of the centre, an
// extended Kalman update with the projection's Jacobian. Two cameras that
// see the ball at two places are thus one consistent measurement of its
// height. A source that reports the height (grSim without projection, a
// stereo system) gives the centre itself: a linear update, H = [I 0].
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/filters/chip_fit.h"
#include "vigil/core/kalman.h"
#include "vigil/ssl/measurements/field_geometry.h"

#include <Eigen/Core>

namespace vigil {

struct ChipFilterOptions {
  double gravity_m_s2 = 9.81;
  /// A flying ball's ground projection, 1-sigma per axis. More than a
  /// ball on the floor's 3 mm: the projection stretches the detection's
  /// noise by H / (H - z), and the filter's linearisation along the
  /// camera's ray is poor while the height is uncertain. (5 mm against 3:
  /// chips_proj 19.52 -> 18.73 mm, the simulated chips at seeds 3 5 7 9
  /// 11 13 9 % less squared error in total (seed 13 27.3 -> 29.5 mm);
  /// 4 and 6 mm are close.)
  double measurement_sigma_m = 0.005;
  /// A measured centre (a source that reports heights), 1-sigma per axis.
  double point_sigma_m = 0.003;
  /// Unmodelled acceleration in flight (spin, drag), 1-sigma over a second.
  /// (Measured on the grSim captures and the simulator's chips: 0.2 against
  /// 0.5 takes chips_noproj from 3.26 to 3.12 mm and the simulated chips
  /// from 38.3 to 31.0 mm; chips_proj stays at 42.6-42.9 mm.)
  double accel_sigma_m_s2 = 0.2;
  /// Quadratic air drag a = -k |v| v, k in 1/m. Off by default: landing()
  /// and the chip fit are closed-form ballistic, and SSL's golf ball drags
  /// little (rho C_d A / (2 m) = 1.2 kg/m^3 * 0.4 * 1.45e-3 m^2 / (2 *
  /// 0.046 kg) = 0.0075 /m: chips_proj 42.9 -> 42.5 mm). grSim's ball slows
  /// about five times as much: 0.039 /m fits its flights and gives
  /// chips_proj 39.8 mm.
  double drag_per_m = 0.0;
  /// Constant deceleration of the horizontal velocity in flight, m/s^2 (>=
  /// 0), whatever the speed: grSim's ball loses about 0.45 m/s^2 in the air
  /// at 1 to 5 m/s alike (its sim_ball truth), which quadratic drag does not
  /// describe. The tracker sets it from what measured flights show
  /// (ssl/filters/flight_deceleration.h); 0: none.
  double horizontal_decel_m_s2 = 0.0;
  /// How wrong the bounce model may be, added to the velocity at a bounce.
  double bounce_velocity_sigma_m_s = 0.25;
  /// A hop lower than this (its apex above the floor contact height) ends
  /// the flight: vision cannot tell it from rolling.
  double min_hop_height_m = 0.01;
};

class ChipFilter {
 public:
  using Vec6 = kalman::Vec<6>;
  using Mat6 = kalman::Mat<6>;

  /// From a batch fit, moved to t (after the last sighting it used).
  void init(const BallisticFit& fit, TimeS t, double contact_z_m, const BallModelChipFixedLoss& model,
            const ChipFilterOptions& o);

  /// From a batch fit of the current hop's sightings, moved to t, keeping
  /// what the flight has done so far (its hops and last bounce): the flight
  /// drifted off the ball and is set right, not begun again.
  void refit(const BallisticFit& fit, TimeS t, const BallModelChipFixedLoss& model, const ChipFilterOptions& o);

  /// From a state of the ball measured in flight (a source that reports
  /// heights): mean and covariance as given, at t.
  void init_state(const Vec6& x, const Mat6& P, TimeS t, double contact_z_m);

  /// Moves the state to t (t >= time()), bouncing as often as it must.
  void predict(TimeS t, const BallModelChipFixedLoss& model, const ChipFilterOptions& o);

  /// The state at t without committing.
  Vec6 peek(TimeS t, const BallModelChipFixedLoss& model, const ChipFilterOptions& o) const;

  /// Innovation of one camera's sighting g (ground projection through the
  /// camera centre c); weight scales 1/R as in the rolling filter.
  kalman::Innovation<2> innovation(const Eigen::Vector2d& g_F_m, const Eigen::Vector3d& c_F_m, double weight,
                                   const ChipFilterOptions& o) const;
  /// Commits an innovation of a sighting from the camera at c_F_m.
  void update(const Eigen::Vector3d& c_F_m, const kalman::Innovation<2>& in);

  /// The same for a measured centre p (x, y and the reported height z);
  /// weight scales 1/R.
  kalman::Innovation<3> innovation_point(const Eigen::Vector3d& p_F_m, double weight,
                                         const ChipFilterOptions& o) const;
  void update_point(const kalman::Innovation<3>& in);

  Eigen::Vector3d position() const { return x_.head<3>(); }
  Eigen::Vector3d velocity() const { return x_.tail<3>(); }
  const Vec6& state() const { return x_; }
  const Mat6& covariance() const { return P_; }
  /// [p_x, p_y, v_x, v_y] and its covariance: the rolling filter's state,
  /// for the hand-back on landing and for outputs.
  static kalman::Vec<4> planar(const Vec6& x) { return {x(0), x(1), x(3), x(4)}; }
  kalman::Mat<4> planar_covariance() const;
  TimeS time() const { return t_; }
  int hops() const { return hops_; }  // floor contacts since the kick
  bool landed() const { return landed_; }
  /// Vertical speed just before the latest bounce (negative), 0 before any.
  double last_impact_vz_m_s() const { return impact_vz_m_s_; }
  /// Where and when the ball will roll again, following the bounce model
  /// from the current state (hop after hop, closed form).
  struct Landing {
    TimeS t_s = 0.0;
    Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
    Eigen::Vector2d v_m_s = Eigen::Vector2d::Zero();
  };
  Landing landing(const BallModelChipFixedLoss& model, const ChipFilterOptions& o) const;

  /// Horizontal speed just before the latest bounce.
  double last_impact_speed_xy_m_s() const { return impact_speed_xy_m_s_; }
  TimeS last_bounce_time() const { return t_bounce_s_; }

 private:
  struct Motion {
    Vec6 x;
    Mat6 P;
    int hops;
    bool landed;
    double impact_vz;
    double impact_speed_xy;
    TimeS t_bounce;
  };
  Motion advance(const Motion& m, TimeS t0, double dt, const BallModelChipFixedLoss& model, const ChipFilterOptions& o,
                 bool with_covariance) const;
  void reset_flight(TimeS t, double contact_z_m);
  void keep_above_floor();

  /// The state from a fit (at its t0, lifted onto the floor if below),
  /// predicted to t: init's and refit's common part.
  void start_from(const BallisticFit& fit, TimeS t, const BallModelChipFixedLoss& model, const ChipFilterOptions& o);

  Vec6 x_ = Vec6::Zero();
  Mat6 P_ = Mat6::Identity();
  TimeS t_ = 0.0;
  double contact_z_m_ = 0.0215;
  int hops_ = 0;
  bool landed_ = false;
  double impact_vz_m_s_ = 0.0;
  double impact_speed_xy_m_s_ = 0.0;
  TimeS t_bounce_s_ = 0.0;
};

}  // namespace vigil
