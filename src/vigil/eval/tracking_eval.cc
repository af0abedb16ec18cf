#include "vigil/eval/tracking_eval.h"

#include "vigil/common/angle.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

namespace vigil {

void TrackingEvaluator::add(const WorldState& world) {
  if (held_ && std::abs(held_->t_s - world.t_s) > 1e-6) evaluate(*held_);
  held_ = world;
}

void TrackingEvaluator::add_raw_ball(TimeS t, const Eigen::Vector2d& p_m) {
  const long k = truth_.ball_at(t);
  if (k >= 0) raw_p_.push_back((p_m - truth_.balls[k].p_m.head<2>()).norm());
}

bool TrackingEvaluator::after_placement(long k) const {
  // Walk back over the grace period looking for a jump between truth rows.
  const double t = truth_.balls[k].t_s;
  for (long i = k; i > 0 && t - truth_.balls[i].t_s <= options_.placement_grace_s; --i) {
    if ((truth_.balls[i].p_m - truth_.balls[i - 1].p_m).head<2>().norm() > options_.placement_jump_m) return true;
  }
  return false;
}

void TrackingEvaluator::evaluate(const WorldState& w) {
  const long k = truth_.ball_at(w.t_s);
  if (k >= 0) {
    const BallTruth& bt = truth_.balls[k];
    ++report_.instants;
    if (w.balls.empty()) {
      ++report_.instants_no_ball;
      series_.emplace_back(w.t_s, std::numeric_limits<double>::quiet_NaN());
    } else {
      const BallEstimate& b = w.balls.front();
      const double e = (b.p_F_m.head<2>() - bt.p_m.head<2>()).norm();
      ball_p_.push_back(e);
      if (!after_placement(k)) ball_p_physical_.push_back(e);
      ball_v_.push_back((b.v_F_m_s.head<2>() - bt.v_m_s.head<2>()).norm());
      series_.emplace_back(w.t_s, e);
      if (e <= options_.within_m) ++report_.instants_within;
      const bool far = e > options_.takeover_m;
      if (far && !was_far_) ++report_.takeovers;
      was_far_ = far;
    }
  }
  const auto [lo, hi] = truth_.robots_at(w.t_s);
  for (std::size_t i = lo; i < hi; ++i) {
    const RobotTruth& rt = truth_.robots[i];
    const RobotEstimate* est = nullptr;
    for (const RobotEstimate& r : w.robots)
      if (r.team == rt.team && r.id == rt.id) est = &r;
    if (!est) {
      ++report_.robot_samples_missing;
      continue;
    }
    robot_p_.push_back((est->p_F_m - rt.p_m).norm());
    robot_v_.push_back((est->v_F_m_s - rt.v_m_s).norm());
    robot_a_.push_back(std::abs(wrap_angle(est->orientation_rad - rt.orientation_rad)));
  }
}

EvalReport TrackingEvaluator::finish() {
  if (held_) {
    evaluate(*held_);
    held_.reset();
  }
  report_.ball_position_m = error_stats(ball_p_);
  report_.ball_position_physical_m = error_stats(ball_p_physical_);
  for (std::size_t i = 1; i < truth_.balls.size(); ++i)
    if ((truth_.balls[i].p_m - truth_.balls[i - 1].p_m).head<2>().norm() > options_.placement_jump_m) ++report_.placements;
  report_.ball_velocity_m_s = error_stats(ball_v_);
  report_.raw_ball_position_m = error_stats(raw_p_);
  report_.robot_position_m = error_stats(robot_p_);
  report_.robot_velocity_m_s = error_stats(robot_v_);
  report_.robot_orientation_rad = error_stats(robot_a_);
  return report_;
}

std::string format_report(const EvalReport& r) {
  std::string s;
  auto row = [&](const char* name, const ErrorStats& e, double scale, const char* unit) {
    s += fmt::format("  {:<26} {:>8.2f} {:>8.2f} {:>8.2f} {:>8.2f} {:>8.2f}  {:<6} n={}\n", name, e.rmse * scale,
                     e.mean * scale, e.median * scale, e.p95 * scale, e.max * scale, unit, e.n);
  };
  s += fmt::format("  {:<26} {:>8} {:>8} {:>8} {:>8} {:>8}\n", "", "rmse", "mean", "median", "p95", "max");
  row("ball position", r.ball_position_m, 1000.0, "mm");
  row("  without placements", r.ball_position_physical_m, 1000.0, "mm");
  row("raw ball detections", r.raw_ball_position_m, 1000.0, "mm");
  row("ball velocity", r.ball_velocity_m_s, 1000.0, "mm/s");
  row("robot position", r.robot_position_m, 1000.0, "mm");
  row("robot velocity", r.robot_velocity_m_s, 1000.0, "mm/s");
  row("robot orientation", r.robot_orientation_rad, 180.0 / 3.141592653589793, "deg");
  s += fmt::format("  primary ball within 100 mm: {:.2f} % of {} instants ({} without any ball)\n",
                   100.0 * r.within_share(), r.instants, r.instants_no_ball);
  s += fmt::format("  placements (truth jumps > 0.3 m; 0.1 s after each left out above): {}\n", r.placements);
  s += fmt::format("  false-ball takeovers (primary > 0.5 m from truth): {}\n", r.takeovers);
  s += fmt::format("  robot truth samples without an estimate: {}\n", r.robot_samples_missing);
  return s;
}

std::string report_json(const EvalReport& r, int indent) {
  auto stats = [](const ErrorStats& e) {
    return nlohmann::json{{"n", e.n}, {"rmse", e.rmse}, {"mean", e.mean}, {"median", e.median}, {"p95", e.p95}, {"max", e.max}};
  };
  nlohmann::json j{{"ball_position_m", stats(r.ball_position_m)},
                   {"ball_position_without_placements_m", stats(r.ball_position_physical_m)},
                   {"placements", r.placements},
                   {"ball_velocity_m_s", stats(r.ball_velocity_m_s)},
                   {"raw_ball_position_m", stats(r.raw_ball_position_m)},
                   {"robot_position_m", stats(r.robot_position_m)},
                   {"robot_velocity_m_s", stats(r.robot_velocity_m_s)},
                   {"robot_orientation_rad", stats(r.robot_orientation_rad)},
                   {"instants", r.instants},
                   {"instants_no_ball", r.instants_no_ball},
                   {"primary_within_100mm_share", r.within_share()},
                   {"takeovers", r.takeovers},
                   {"robot_samples_missing", r.robot_samples_missing}};
  return j.dump(indent);
}

}  // namespace vigil
