// Deterministic motion of a ball on the floor under the straight two-phase
// model (SSL_BallModelStraightTwoPhase):
//
//   speed s > k_switch * s_kick :  ds/dt = acc_slide   (sliding)
//   otherwise                    :  ds/dt = acc_roll    (rolling)
//   s reaches 0                  :  the ball stops and stays.
//
// The direction of motion does not change. Integration is exact (piecewise
// constant deceleration), so a prediction over 1 ms and over 1 s agree.
#pragma once

#include "vigil/ssl/measurements/field_geometry.h"

#include <Eigen/Core>

namespace vigil {

struct BallMotion {
  Eigen::Vector2d p_m;
  Eigen::Vector2d v_m_s;
};

/// Advances (p, v) by dt >= 0 seconds. s_kick_m_s is the speed the ball had
/// when it was last kicked (decides the phase); pass 0 to use rolling only.
BallMotion advance_ball(const Eigen::Vector2d& p_m, const Eigen::Vector2d& v_m_s, double dt_s,
                        const BallModelStraightTwoPhase& model, double s_kick_m_s);

/// Where a ball moving at v will come to rest, and after how long.
struct BallStop {
  Eigen::Vector2d p_m;
  double t_s;
};
BallStop ball_stop(const Eigen::Vector2d& p_m, const Eigen::Vector2d& v_m_s,
                   const BallModelStraightTwoPhase& model, double s_kick_m_s);

}  // namespace vigil
