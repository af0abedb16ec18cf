// A motion-capture marker rides on the ball's surface, and a ball spins in
// flight, so the marker circles the ball's centre: its path is the centre's
// gravity parabola plus a circle at a constant rate (nothing torques a ball in
// free flight). The shared recording's flights, levelled and scaled to
// gravity (mocap_juggling.h), miss a gravity parabola by 3.0-6.5 mm RMS; a
// parabola plus a circle fits all seven to 0.8-2.3 mm, mostly at 4-8 rad/s
// and 7-22 mm of radius. A camera sees the ball's centre, not its
// marker, so the renderer is given the centre's parabola this fit finds.
//
// The model, with tau = t - t_ref (the flight's middle):
//   marker(t) = c0 + c1 tau - g/2 tau^2 e_z + A cos(w tau) + B sin(w tau)
// c0 also holds the marker's offset along the spin axis, which no fit can
// tell from the centre; it is constant through a flight and at most a
// radius. For a given w the model is linear and the same design matrix
// serves all three axes; w is searched on a grid and refined by golden
// section.
//
// The spin is believed only when the flight can show it and it pays:
//   - w T of at least min_turn_rad over the flight's T (a shorter arc is
//     itself nearly a parabola and trades off against c1 and the curvature);
//   - a circle no larger than max_radius_m (the marker is on the surface);
//   - the residual RMS below the plain gravity parabola's by min_gain.
// Otherwise the fit is that parabola and the offset is zero.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace vigil::sim {

struct MarkerSpinOptions {
  double min_turn_rad = 3.14159265358979323846;  // half a turn
  double max_spin_rad_s = 60.0;                   // about 10 turns a second
  double spin_step_rad_s = 0.25;                  // the grid before refinement
  double max_radius_m = 0.04;                     // a juggling ball up to 80 mm across
  double min_gain = 2.0;                          // parabola RMS / spin RMS
};

struct MarkerSpinFit {
  bool spinning = false;
  double t_ref_s = 0.0;
  double spin_rad_s = 0.0;
  Eigen::Vector3d c0_W = Eigen::Vector3d::Zero(), c1_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero(), b_W = Eigen::Vector3d::Zero();  // the circle's cos, sin terms
  double gravity_m_s2 = 9.81;
  double parabola_rms_m = 0.0;  // the plain gravity parabola's residual
  double rms_m = 0.0;           // the chosen model's residual
  double radius_m = 0.0;        // the circle's largest offset (0 without spin)

  /// The ball's centre (up to the constant axial offset) and its velocity.
  Eigen::Vector3d centre(double t_s) const;
  Eigen::Vector3d velocity(double t_s) const;
  /// The marker minus the centre: zero without spin.
  Eigen::Vector3d marker_offset(double t_s) const;
};

/// Fits samples i0..i1 (inclusive, at least 6) of one flight. Throws
/// std::invalid_argument for fewer samples, non-ascending times or
/// non-positive options.
MarkerSpinFit fit_marker_spin(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& p_W, int i0, int i1,
                              double gravity_m_s2, const MarkerSpinOptions& options = {});

}  // namespace vigil::sim
