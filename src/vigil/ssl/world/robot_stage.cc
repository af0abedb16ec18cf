#include "vigil/ssl/world/robot_stage.h"

#include <cmath>

namespace vigil {

void track_robots(const TrackerOptions& o, const CameraRegistry& cameras, const JoinedStep& step,
                  TrackerData& d) {
  // Tracks are predicted lazily, when a detection arrives for them: a camera
  // frame sees a quarter of the field, so most robots wait. Outputs and the
  // ball's contact model use peek(), which predicts the mean on the fly.
  for (RobotTrack& r : d.robots) r.seen_this_step = false;

  // Best detection per track: the joiner merged cameras already; two left
  // with one id are a misdetection, and the one nearer the track wins.
  std::array<int, kMaxRobotTracks> best{};
  std::array<double, kMaxRobotTracks> best_d2{};
  best.fill(-1);
  for (int i = 0; i < static_cast<int>(step.robots.size()); ++i) {
    const JoinedRobot& jr = step.robots[i];
    const int k = robot_index(jr.team, jr.id);
    const RobotTrack& t = d.robots[k];
    const double d2 = t.active ? (jr.p_F_m - t.filter.position_at(step.t_s)).squaredNorm() : 0.0;
    if (best[k] >= 0) {
      ++d.counters.duplicate_robot_detections;
      if (d2 >= best_d2[k]) continue;
    }
    best[k] = i;
    best_d2[k] = d2;
  }

  for (int k = 0; k < kMaxRobotTracks; ++k) {
    RobotTrack& t = d.robots[k];
    if (best[k] < 0) continue;
    const JoinedRobot& jr = step.robots[best[k]];
    const bool has_theta = !std::isnan(jr.orientation_rad);
    const double w = jr.weight / cameras.options().max_confidence;
    if (t.active) t.filter.predict(step.t_s, o.robot_filter);
    const double jump = t.active ? (jr.p_F_m - t.filter.position()).norm() : 0.0;
    if (!t.active || jump > o.robots.gate_distance_m) {
      if (t.active) ++d.counters.robot_reinits;
      t.filter.init(jr.p_F_m, has_theta ? jr.orientation_rad : (t.active ? t.filter.orientation() : 0.0),
                    step.t_s, o.robot_filter);
      t.active = true;
      t.visibility = 1.0;
    } else if (has_theta) {
      t.filter.update_pose(t.filter.innovation_pose(jr.p_F_m, jr.orientation_rad, w, o.robot_filter), o.robot_filter);
    } else {
      t.filter.update_position(jr.p_F_m, w, o.robot_filter);
    }
    t.seen_this_step = true;
    t.t_last_seen_s = step.t_s;
  }

  for (RobotTrack& t : d.robots) {
    if (!t.active) continue;
    bool expected = t.seen_this_step;
    if (!expected) {
      const Eigen::Vector2d p = t.filter.position_at(step.t_s);
      for (int s = 0; s < kMaxCameras && !expected; ++s)
        expected = (step.camera_mask >> s & 1u) && cameras.covers(s, p, step.t_s);
    }
    if (expected) t.visibility += 0.2 * ((t.seen_this_step ? 1.0 : 0.0) - t.visibility);
    if (step.t_s - t.t_last_seen_s > o.robots.timeout_s) t.active = false;
  }
}

void robot_bodies_at(const TrackerData& d, TimeS t, std::vector<RobotBody>& out, std::vector<int>* indices) {
  for (int k = 0; k < kMaxRobotTracks; ++k) {
    const RobotTrack& r = d.robots[k];
    if (!r.active) continue;
    const RobotFilter::Vec6 x = r.filter.peek(t);
    out.push_back(RobotBody{x.head<2>(), x(2), x.segment<2>(3), x(5)});
    if (indices) indices->push_back(k);
  }
}

}  // namespace vigil
