// Constants the SSL tests share: SSL-Vision's frame interval, the ball, the
// detection noise of the grSim captures, and two cameras above the field.
#pragma once

#include <Eigen/Core>

namespace vigil::testing {

inline constexpr double kDt60 = 1.0 / 60.0;         // one frame at 60 Hz
inline constexpr double kBallRadius_m = 0.0215;     // a resting ball's centre height: vision's projection plane
inline constexpr double kVisionSigma_m = 0.003;     // detection noise per axis
inline const Eigen::Vector3d kCamA(3.0, 2.25, 4.0);   // two ceiling cameras over one half
inline const Eigen::Vector3d kCamB(-3.0, 2.25, 4.0);

}  // namespace vigil::testing
