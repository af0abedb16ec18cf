#include "vigil/ssl/filters/ball_motion.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vigil {
namespace {

// Speed below which a ball is taken to be at rest; avoids dividing by ~0.
constexpr double kRestSpeed_m_s = 1e-6;

struct ScalarMotion {
  double distance_m = 0.0;
  double speed_m_s = 0.0;
  double elapsed_s = 0.0;
};

// Travels along a line for at most dt, crossing from slide to roll and to
// rest as needed.
ScalarMotion advance_speed(double s, double dt, const BallModelStraightTwoPhase& m, double s_kick) {
  ScalarMotion out{0.0, s, 0.0};
  const double s_switch = m.k_switch * s_kick;
  const double acc_slide = std::min(m.acc_slide_m_s2, -1e-9);
  const double acc_roll = std::min(m.acc_roll_m_s2, -1e-9);
  double remaining = dt;
  while (remaining > 0.0 && out.speed_m_s > kRestSpeed_m_s) {
    const bool sliding = s_kick > 0.0 && out.speed_m_s > s_switch;  // s_kick = 0: rolling only
    const double a = sliding ? acc_slide : acc_roll;
    const double s_end = sliding ? s_switch : 0.0;
    const double t_phase = (out.speed_m_s - s_end) / -a;
    const double h = std::min(remaining, t_phase);
    out.distance_m += out.speed_m_s * h + 0.5 * a * h * h;
    out.speed_m_s = (h == t_phase) ? s_end : out.speed_m_s + a * h;
    out.elapsed_s += h;
    remaining -= h;
  }
  return out;
}

}  // namespace

BallMotion advance_ball(const Eigen::Vector2d& p_m, const Eigen::Vector2d& v_m_s, double dt_s,
                        const BallModelStraightTwoPhase& model, double s_kick_m_s) {
  const double s = v_m_s.norm();
  if (s <= kRestSpeed_m_s || dt_s <= 0.0) return {p_m, dt_s <= 0.0 ? v_m_s : Eigen::Vector2d::Zero()};
  const Eigen::Vector2d u = v_m_s / s;
  const ScalarMotion m = advance_speed(s, dt_s, model, s_kick_m_s);
  return {p_m + u * m.distance_m, u * m.speed_m_s};
}

BallStop ball_stop(const Eigen::Vector2d& p_m, const Eigen::Vector2d& v_m_s,
                   const BallModelStraightTwoPhase& model, double s_kick_m_s) {
  const double s = v_m_s.norm();
  if (s <= kRestSpeed_m_s) return {p_m, 0.0};
  const ScalarMotion m = advance_speed(s, std::numeric_limits<double>::infinity(), model, s_kick_m_s);
  return {p_m + v_m_s / s * m.distance_m, m.elapsed_s};
}

}  // namespace vigil
