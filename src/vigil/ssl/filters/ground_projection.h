// Where SSL-Vision reports a ball that is not on the floor.
//
// Vision finds the ball's blob in the image and intersects the camera ray
// through it with the plane of a resting ball's centre (z = ball radius).
// A ball at height z above that plane is therefore reported further from
// the camera than it is, on the line from the camera centre C through the
// ball:  g = C + (p - C) * (C_z - r) / (C_z - p_z).
// grSim does the same ("project airborne balls", verified on its chips_proj
// capture: 5 mm residual with the plane at the radius, 15 mm at z = 0).
// These few lines are the measurement model of the chip filter and fit.
#pragma once

#include <Eigen/Core>

#include <cmath>

namespace vigil {

/// Ground projection of ball centre p through camera centre c onto the
/// plane z = plane_z_m. Requires c.z() > p.z() (the camera sees it from above).
inline Eigen::Vector2d ground_projection(const Eigen::Vector3d& p_m, const Eigen::Vector3d& c_m, double plane_z_m) {
  const double s = (c_m.z() - plane_z_m) / (c_m.z() - p_m.z());
  return c_m.head<2>() + (p_m.head<2>() - c_m.head<2>()) * s;
}

/// d ground_projection / d p (2x3).
inline Eigen::Matrix<double, 2, 3> ground_projection_jacobian(const Eigen::Vector3d& p_m, const Eigen::Vector3d& c_m,
                                                             double plane_z_m) {
  const double h = c_m.z() - plane_z_m;
  const double depth = c_m.z() - p_m.z();
  const double s = h / depth;
  Eigen::Matrix<double, 2, 3> J;
  J << s, 0.0, (p_m.x() - c_m.x()) * s / depth,  //
      0.0, s, (p_m.y() - c_m.y()) * s / depth;
  return J;
}

}  // namespace vigil
