#include "vigil/ssl/eval/tracking_eval.h"

#include "vigil/core/angle.h"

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

bool after_placement(const GroundTruth& truth, long k, const EvalOptions& options) {
  // Walk back over the grace period looking for a jump between truth rows.
  const double t = truth.balls[static_cast<std::size_t>(k)].t_s;
  for (long i = k; i > 0 && t - truth.balls[static_cast<std::size_t>(i)].t_s <= options.placement_grace_s; --i) {
    const auto& b = truth.balls;
    if ((b[static_cast<std::size_t>(i)].p_m - b[static_cast<std::size_t>(i - 1)].p_m).head<2>().norm() >
        options.placement_jump_m)
      return true;
  }
  return false;
}

bool TrackingEvaluator::after_placement(long k) const { return vigil::after_placement(truth_, k, options_); }

void TrackingEvaluator::evaluate(const WorldState& w) {
  const long k = truth_.ball_at(w.t_s);
  if (k >= 0) {
    const BallTruth& bt = truth_.balls[k];
    ++report_.instants;
    double e = std::numeric_limits<double>::quiet_NaN();
    if (w.balls.empty()) {
      ++report_.instants_no_ball;
    } else {
      const BallEstimate& b = w.balls.front();
      e = (b.p_F_m.head<2>() - bt.p_m.head<2>()).norm();
      ball_p_.push_back(e);
      if (!after_placement(k)) ball_p_physical_.push_back(e);
      ball_v_.push_back((b.v_F_m_s.head<2>() - bt.v_m_s.head<2>()).norm());
      if (e <= options_.within_m) ++report_.instants_within;
      const bool far = e > options_.takeover_m;
      if (far && !was_far_) ++report_.takeovers;
      was_far_ = far;
    }
    series_.emplace_back(w.t_s, e);
    evaluate_ball_tracks(w, k, e);
  }
  evaluate_robots(w);
}

void TrackingEvaluator::evaluate_ball_tracks(const WorldState& w, long k, double e) {
  const bool has = !w.balls.empty();
  const std::uint32_t id = has ? w.balls.front().track_id : 0;
  // Continuity: only between instants whose truth ball did not jump, since
  // after a placement a new track is the right answer.
  if (prev_ball_ && !after_placement(k) &&
      (truth_.balls[k].p_m - truth_.balls[prev_ball_->truth_index].p_m).head<2>().norm() <= options_.placement_jump_m) {
    BallContinuity& c = report_.continuity;
    c.continuous_s += w.t_s - prev_ball_->t_s;
    if (prev_ball_->has_ball && !has) ++c.dropouts;
    if (prev_ball_->has_ball && has && prev_ball_->track_id != id) ++c.id_changes;
  }
  prev_ball_ = BallInstant{w.t_s, k, has, id};

  // Losses and re-acquisition.
  Reacquisition& r = report_.reacquisition;
  if (!t_first_) t_first_ = w.t_s;
  const bool within = has && e <= options_.within_m;
  if (!acquired_) {
    if (within) {
      acquired_ = true;
      r.first_within_s = w.t_s - *t_first_;
    }
  } else if (lost_ && within) {
    lost_ = false;
    reacquire_.push_back(w.t_s - t_loss_);
    if (!loss_at_placement_) reacquire_physical_.push_back(w.t_s - t_loss_);
  } else if (!lost_ && !within) {
    lost_ = true;
    t_loss_ = w.t_s;
    loss_at_placement_ = after_placement(k);
    ++r.losses;
    if (loss_at_placement_) ++r.at_placements;
  }
}

void TrackingEvaluator::evaluate_robots(const WorldState& w) {
  const auto [lo, hi] = truth_.robots_at(w.t_s);
  if (lo == hi) return;  // no robot truth at this instant: nothing to compare
  RobotIdentity& id = report_.robot_identity;
  // Truth rows of two capture times closer than the tolerance would name a
  // robot twice; each true robot counts once, with its row nearest in time.
  std::map<std::pair<int, int>, std::size_t> rows;
  for (std::size_t i = lo; i < hi; ++i) {
    const RobotTruth& rt = truth_.robots[i];
    const auto [it, fresh] = rows.try_emplace({static_cast<int>(rt.team), rt.id}, i);
    if (!fresh && std::abs(rt.t_s - w.t_s) < std::abs(truth_.robots[it->second].t_s - w.t_s)) it->second = i;
  }
  std::map<std::pair<int, int>, RobotInstant> now;
  for (const auto& [key, i] : rows) {
    const RobotTruth& rt = truth_.robots[i];
    const RobotEstimate* est = nullptr;
    for (const RobotEstimate& r : w.robots)
      if (r.team == rt.team && r.id == rt.id) est = &r;
    RobotInstant cur{w.t_s, est != nullptr, false};
    const auto prev = prev_robot_.find(key);
    if (prev != prev_robot_.end()) id.robot_s += w.t_s - prev->second.t_s;
    if (!est) {
      ++report_.robot_samples_missing;
      if (prev != prev_robot_.end() && prev->second.has_estimate) ++id.breaks;
      now[key] = cur;
      continue;
    }
    robot_p_.push_back((est->p_F_m - rt.p_m).norm());
    robot_v_.push_back((est->v_F_m_s - rt.v_m_s).norm());
    robot_a_.push_back(std::abs(wrap_angle(est->orientation_rad - rt.orientation_rad)));
    ++id.samples;
    if ((est->p_F_m - rt.p_m).norm() > options_.robot_on_m) {
      for (const auto& [other, j] : rows)
        if (other != key && (est->p_F_m - truth_.robots[j].p_m).norm() <= options_.robot_on_m) cur.on_other = true;
    }
    if (cur.on_other) {
      ++id.samples_on_other;
      // A switch begins here unless the previous instant already showed it
      // on the wrong robot.
      if (prev == prev_robot_.end() || !prev->second.on_other) ++id.switches;
    }
    now[key] = cur;
  }
  for (const RobotEstimate& r : w.robots)
    if (!now.count({static_cast<int>(r.team), r.id})) ++id.phantom_samples;
  // Robots missing from this instant's truth start afresh when they return.
  prev_robot_ = std::move(now);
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
  report_.reacquisition.all_s = error_stats(reacquire_);
  report_.reacquisition.without_placements_s = error_stats(reacquire_physical_);
  report_.reacquisition.unrecovered = lost_ ? 1 : 0;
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
  const BallContinuity& c = r.continuity;
  s += fmt::format("  primary ball track breaks: {} in {:.1f} s of continuous truth, {:.2f} per minute "
                   "({} track id changes, {} dropouts)\n",
                   c.breaks(), c.continuous_s, c.breaks_per_minute(), c.id_changes, c.dropouts);
  const Reacquisition& q = r.reacquisition;
  s += fmt::format("  ball losses (primary absent or > 100 mm after being within): {} ({} at placements, {} not "
                   "recovered); first within 100 mm after {}\n",
                   q.losses, q.at_placements, q.unrecovered,
                   q.first_within_s < 0 ? std::string("never") : fmt::format("{:.3f} s", q.first_within_s));
  s += fmt::format("  {:<26} {:>8} {:>8} {:>8}\n", "time to re-acquire", "mean", "p95", "max");
  auto loss_row = [&](const char* name, const ErrorStats& e) {
    if (e.n == 0) s += fmt::format("  {:<26} {:>8} {:>8} {:>8}  s      n=0\n", name, "-", "-", "-");
    else s += fmt::format("  {:<26} {:>8.3f} {:>8.3f} {:>8.3f}  s      n={}\n", name, e.mean, e.p95, e.max, e.n);
  };
  loss_row("  every loss", q.all_s);
  loss_row("  not at placements", q.without_placements_s);
  const RobotIdentity& id = r.robot_identity;
  s += fmt::format("  robot identity: {} switches onto another robot ({} of {} samples on another robot), {} track "
                   "breaks ({:.2f} per robot-minute), {} estimates of robots not in the truth\n",
                   id.switches, id.samples_on_other, id.samples, id.breaks, id.breaks_per_robot_minute(),
                   id.phantom_samples);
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
  const BallContinuity& c = r.continuity;
  j["ball_track_continuity"] = {{"breaks", c.breaks()},
                                {"id_changes", c.id_changes},
                                {"dropouts", c.dropouts},
                                {"continuous_truth_s", c.continuous_s},
                                {"breaks_per_minute", c.breaks_per_minute()}};
  const Reacquisition& q = r.reacquisition;
  j["reacquisition"] = {{"losses", q.losses},
                        {"at_placements", q.at_placements},
                        {"unrecovered", q.unrecovered},
                        {"first_within_s", q.first_within_s < 0 ? nlohmann::json(nullptr) : nlohmann::json(q.first_within_s)},
                        {"all_s", stats(q.all_s)},
                        {"without_placements_s", stats(q.without_placements_s)}};
  const RobotIdentity& id = r.robot_identity;
  j["robot_identity"] = {{"samples", id.samples},
                         {"samples_on_other_robot", id.samples_on_other},
                         {"switches", id.switches},
                         {"track_breaks", id.breaks},
                         {"robot_time_s", id.robot_s},
                         {"breaks_per_robot_minute", id.breaks_per_robot_minute()},
                         {"phantom_samples", id.phantom_samples}};
  return j.dump(indent);
}

}  // namespace vigil
