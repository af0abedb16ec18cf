#include "vigil/ssl/sim/ball_flight.h"

#include <algorithm>
#include <cmath>

namespace vigil::sim {

double time_to_floor(double z_m, double vz_m_s, const FlightOptions& o) {
  // z + vz t - g t^2 / 2 = r: the later root. Written as 2h / (sqrt - vz)
  // when vz < 0 so that a ball just above the floor does not lose its few
  // microseconds to cancellation.
  const double h = std::max(0.0, z_m - o.ball_radius_m);
  const double root = std::sqrt(vz_m_s * vz_m_s + 2.0 * o.gravity_m_s2 * h);
  if (vz_m_s < 0.0) return 2.0 * h / (root - vz_m_s);
  return (vz_m_s + root) / o.gravity_m_s2;
}

double fly(FlyingBall& b, double dt_s, const BallModelChipFixedLoss& model, const FlightOptions& o) {
  const double g = o.gravity_m_s2;
  double left = dt_s;
  while (b.airborne && left > 0.0) {
    const double tau = time_to_floor(b.p_m.z(), b.v_m_s.z(), o);
    if (tau > left) {
      b.p_m += b.v_m_s * left;
      b.p_m.z() -= 0.5 * g * left * left;
      b.v_m_s.z() -= g * left;
      return 0.0;
    }
    b.p_m.head<2>() += b.v_m_s.head<2>() * tau;
    b.p_m.z() = o.ball_radius_m;
    const double vz_in = b.v_m_s.z() - g * tau;
    left -= tau;
    b.v_m_s.head<2>() *= b.hops == 0 ? model.damping_xy_first_hop : model.damping_xy_other_hops;
    b.v_m_s.z() = -model.damping_z * vz_in;
    ++b.hops;
    if (b.v_m_s.z() * b.v_m_s.z() < 2.0 * g * o.min_hop_height_m) {
      b.v_m_s.z() = 0.0;
      b.airborne = false;
      return left;
    }
  }
  return 0.0;
}

}  // namespace vigil::sim
