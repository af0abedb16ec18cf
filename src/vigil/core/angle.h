// Angles in rad. Orientation differences must be wrapped before they enter a
// filter, or a robot turning through +-pi looks like it spun a full circle.
#pragma once

#include <cmath>

namespace vigil {

/// Wraps an angle to [-pi, pi).
inline double wrap_angle(double a_rad) {
  constexpr double kTwoPi = 6.283185307179586;
  a_rad = std::fmod(a_rad + 3.141592653589793, kTwoPi);
  if (a_rad < 0) a_rad += kTwoPi;
  return a_rad - 3.141592653589793;
}

}  // namespace vigil
