// A chipped ball in the air: ballistic flight under gravity (no drag; a
// golf ball at 5 m/s loses a few per cent over a chip, less than vision
// noise), bounces on the floor that keep damping_z of the vertical speed and
// damping_xy_* of the horizontal one (SSL_BallModelChipFixedLoss), and the
// hop after which it is low enough to count as rolling. Integration is
// exact, contact times solved in closed form, so the result does not depend
// on the step length.
#pragma once

#include "vigil/ssl/measurements/field_geometry.h"

#include <Eigen/Core>

namespace vigil::sim {

struct FlyingBall {
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();    // centre; z = radius when on the floor
  Eigen::Vector3d v_m_s = Eigen::Vector3d::Zero();
  int hops = 0;            // floor contacts since the kick
  bool airborne = false;
};

struct FlightOptions {
  double ball_radius_m = 0.0215;
  double gravity_m_s2 = 9.81;
  /// A bounce that would lift the ball less than this ends the flight: it
  /// rolls on (vz = 0, z = radius). 5 mm is below what vision can tell
  /// apart from the floor.
  double min_hop_height_m = 0.005;
};

/// Advances an airborne ball by dt >= 0 s. Returns the time left of dt when
/// the ball lands for good (it is then on the floor with airborne == false
/// and the caller rolls it on for that time), or 0.
double fly(FlyingBall& ball, double dt_s, const BallModelChipFixedLoss& model, const FlightOptions& o);

/// When the centre of a ball at height z (above radius) moving up at vz
/// comes down to the floor contact height.
double time_to_floor(double z_m, double vz_m_s, const FlightOptions& o);

}  // namespace vigil::sim
