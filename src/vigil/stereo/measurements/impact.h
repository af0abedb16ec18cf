#pragma once
// An impact on a ball, as a sensor reports it (the paper's microphone on the
// paddle, or an impacts file): when, and optionally the striking body's
// state, from which an impact model gives the ball's new velocity.

#include <Eigen/Core>
#include <optional>

namespace vigil {

/// The state of the body that strikes the ball (paddle, hand) at an impact.
struct StrikingBody {
  Eigen::Vector3d position_m;
  Eigen::Vector3d velocity_m_s;
};

struct ImpactReport {
  double t_s = 0.0;
  std::optional<StrikingBody> body;
};

}  // namespace vigil
