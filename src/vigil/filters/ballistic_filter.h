// Kalman filter for one ball in free flight: the juggling sensor's observer.
//
// State x = [p (3), v (3)], world frame (z up), SI. Process model: Newton's
// law under gravity, plus an optional quadratic air drag a = -k |v| v.
//   Without drag the flight is integrated exactly:
//     p <- p + v dt + g dt^2 / 2,  v <- v + g dt,  F = [I dt*I; 0 I]
//   (the paper's A_s and u_s). With drag, RK4 in steps of at most 2 ms and
//   the linearised F of each step.
// Process noise: white acceleration of spectral density q for everything
// Newton's law misses (spin, drag error, wrong g): the paper's n_N.
//
// Measurements come in two kinds:
//   - one camera's ball centroid (2 pixels), through the camera's projection
//     and its Jacobian (an extended Kalman update). A ball seen by only one
//     camera (the other occluded or out of frame) still corrects the filter,
//     which the paper's stereo-only observer could not do;
//   - a triangulated 3D position (the paper's p+), for initialisation.
// The paper's dead-beat observer is the special case of an infinite process
// noise; a Kalman gain is the principled choice it names (footnote 2).
//
// Impacts: an impact makes the velocity jump. When the striking body's state
// is known, the jump comes from a restitution model; otherwise the velocity is
// uncertain again. Impacts that nobody reported are found from the
// innovations (a measurement that fails the gate of a flying ball).
#pragma once

#include "vigil/cameras/pinhole_camera.h"
#include "vigil/filters/kalman.h"
#include "vigil/measurements/impact.h"

#include <Eigen/Core>
#include <optional>

namespace vigil {

struct BallisticFilterOptions {
  Eigen::Vector3d gravity_m_s2{0.0, 0.0, -9.81};
  /// Quadratic drag coefficient k (1/m) in a = -k |v| v: rho C_d A / (2 m).
  /// 0 for heavy juggling balls over short flights; a table-tennis ball has
  /// about 0.1-0.2.
  double drag_per_m = 0.0;
  /// Unmodelled acceleration, 1-sigma over one second (q = sigma^2).
  double accel_sigma_m_s2 = 0.5;
  /// Uncertainty of a fresh track's velocity (thrown balls reach ~8 m/s).
  double init_velocity_sigma_m_s = 4.0;
  /// Impact with the striking body's state: restitution along the body's
  /// motion, and the uncertainty left in the new velocity.
  double restitution = 0.8;
  double impact_velocity_sigma_m_s = 0.6;
  /// Impact without the body's state (times only, or found from the
  /// innovations): the velocity is this uncertain afterwards.
  double unknown_impact_velocity_sigma_m_s = 4.0;
};

struct BallisticState {
  double t_s = 0.0;
  kalman::Vec<6> x = kalman::Vec<6>::Zero();
  kalman::Mat<6> P = kalman::Mat<6>::Identity();
  Eigen::Vector3d position() const { return x.head<3>(); }
  Eigen::Vector3d velocity() const { return x.tail<3>(); }
  Eigen::Matrix3d position_covariance() const { return P.topLeftCorner<3, 3>(); }
};

class BallisticFilter {
 public:
  explicit BallisticFilter(const BallisticFilterOptions& options = {}) : o_(options) {}

  void init(double t_s, const Eigen::Vector3d& p_m, const Eigen::Matrix3d& P_p,
            const Eigen::Vector3d& v_m_s, double velocity_sigma_m_s);

  /// Moves the state to t_s (>= time(); earlier times are ignored: the
  /// caller keeps measurements in capture order).
  void predict(double t_s);
  /// The state at t_s without committing: the paper's forward extrapolation
  /// F^(L + j tau_r)(w_hat) for the robot's 1 kHz output.
  BallisticState peek(double t_s) const;

  /// Innovation of a centroid in one camera against the current state; no
  /// value when the ball is behind that camera.
  std::optional<kalman::Innovation<2>> pixel_innovation(const PinholeCamera& camera,
                                                        const Eigen::Vector2d& pixel,
                                                        const Eigen::Matrix2d& R_px2) const;
  void apply_pixel_update(const PinholeCamera& camera, const Eigen::Matrix2d& R_px2,
                          const kalman::Innovation<2>& in);

  kalman::Innovation<3> position_innovation(const Eigen::Vector3d& z_m,
                                            const Eigen::Matrix3d& R_m2) const;
  void apply_position_update(const Eigen::Matrix3d& R_m2, const kalman::Innovation<3>& in);

  /// An impact at the current time (predict() to the impact time first).
  void apply_impact(const std::optional<StrikingBody>& body);

  const BallisticState& state() const { return s_; }
  double time() const { return s_.t_s; }
  const BallisticFilterOptions& options() const { return o_; }

 private:
  static void propagate(const BallisticFilterOptions& o, BallisticState& s, double dt);
  BallisticFilterOptions o_;
  BallisticState s_;
};

}  // namespace vigil
