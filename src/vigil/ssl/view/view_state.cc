#include "vigil/ssl/view/view_state.h"

#include <nlohmann/json.hpp>

#include <cmath>

namespace vigil::view {

namespace {

// Millimetres as integers where a browser draws pixels: a third of the bytes.
int mm(double m) { return static_cast<int>(std::lround(m * 1000.0)); }
double round3(double x) { return std::isfinite(x) ? std::round(x * 1000.0) / 1000.0 : 0.0; }

}  // namespace

TrackerView tracker_view(const Tracker& tracker, TimeS t, double horizon_s, double step_s) {
  TrackerView v;
  v.path_step_s = step_s;
  WorldState ahead;
  for (double dt = step_s; dt <= horizon_s + 1e-9; dt += step_s) {
    tracker.state_at(t + dt, ahead);
    if (ahead.balls.empty()) break;
    v.ball_path_m.push_back(ahead.balls.front().p_F_m);
  }
  for (int slot = 0; slot < kMaxCameras; ++slot) {
    const CameraState& c = tracker.cameras().camera(slot);
    if (c.camera_id < 0 || c.frames == 0) continue;
    const bool same_clock = c.latency_samples > 0 && std::abs(c.latency_mean_s) < 10.0;
    v.cameras.push_back({c.camera_id, c.frames, c.frame_interval_s > 0 ? 1.0 / c.frame_interval_s : 0.0,
                         same_clock ? c.latency_mean_s : NAN});
  }
  return v;
}

std::string view_state_json(const WorldState& w, const FieldGeometry& f, const std::map<int, CameraFrame>& frames,
                            const ViewSource& src, const TrackerView* tracker) {
  using nlohmann::json;
  json j;
  j["t"] = w.t_s;
  j["source"] = {{"mode", src.mode},       {"tracker", src.tracker},       {"rate_hz", round3(src.rate_hz)}, {"speed", src.speed},
                 {"paused", src.paused},   {"from", src.t_from_s},           {"to", src.t_to_s},
                 {"packets", src.packets}, {"undecodable", src.undecodable}};
  if (src.clock_known)
    j["source"]["clock"] = {{"drift", std::round(src.clock_drift * 1e6) / 1e6},
                            {"latency_ms", round3(src.clock_latency_s * 1e3)},
                            {"horizon_ms", round3(src.horizon_s * 1e3)}};
  j["field"] = {{"length", mm(f.field_length_m)}, {"width", mm(f.field_width_m)},
                {"boundary", mm(f.boundary_width_m)}, {"goal_width", mm(f.goal_width_m)},
                {"goal_depth", mm(f.goal_depth_m)}, {"ball_radius", mm(f.ball_radius_m)},
                {"robot_radius", mm(f.max_robot_radius_m)}, {"penalty_depth", mm(f.penalty_area_depth_m)},
                {"penalty_width", mm(f.penalty_area_width_m)}, {"center_radius", mm(f.center_circle_radius_m)}};
  // SSL-Vision's own markings, when it sends them: the page draws these.
  json lines = json::array(), arcs = json::array();
  for (const FieldLine& l : f.lines)
    lines.push_back({mm(l.p1_m.x()), mm(l.p1_m.y()), mm(l.p2_m.x()), mm(l.p2_m.y()), mm(l.thickness_m)});
  for (const FieldArc& a : f.arcs)
    arcs.push_back({mm(a.center_m.x()), mm(a.center_m.y()), mm(a.radius_m), round3(a.a1_rad), round3(a.a2_rad),
                    mm(a.thickness_m)});
  j["field"]["lines"] = std::move(lines);
  j["field"]["arcs"] = std::move(arcs);
  if (tracker != nullptr) {
    json path = json::array(), cams = json::array();
    for (const Eigen::Vector3d& p : tracker->ball_path_m) path.push_back({mm(p.x()), mm(p.y()), mm(p.z())});
    for (const TrackerView::Camera& c : tracker->cameras)
      cams.push_back({{"id", c.id}, {"frames", c.frames}, {"rate_hz", round3(c.rate_hz)},
                      {"latency_ms", std::isfinite(c.latency_s) ? json(round3(c.latency_s * 1e3)) : json(nullptr)}});
    j["tracker"] = {{"path", std::move(path)}, {"path_step_s", tracker->path_step_s}, {"cameras", std::move(cams)},
                    {"step_us", std::isfinite(tracker->step_us) ? json(round3(tracker->step_us)) : json(nullptr)}};
  }
  json balls = json::array();
  for (const BallEstimate& b : w.balls) {
    // The position's 2x2 covariance, mm^2: the page draws its 2-sigma ellipse.
    const double sxx = b.covariance(0, 0) * 1e6, sxy = b.covariance(0, 1) * 1e6, syy = b.covariance(1, 1) * 1e6;
    balls.push_back({{"id", b.track_id}, {"x", mm(b.p_F_m.x())}, {"y", mm(b.p_F_m.y())}, {"z", mm(b.p_F_m.z())},
                     {"vx", mm(b.v_F_m_s.x())}, {"vy", mm(b.v_F_m_s.y())}, {"vz", mm(b.v_F_m_s.z())},
                     {"cov", {round3(sxx), round3(sxy), round3(syy)}}, {"visibility", round3(b.visibility)},
                     {"score", round3(b.score)}, {"dribbled", b.dribbled}});
  }
  j["balls"] = std::move(balls);
  json robots = json::array();
  for (const RobotEstimate& r : w.robots) {
    robots.push_back({{"team", r.team == Team::kYellow ? "yellow" : "blue"}, {"id", r.id}, {"x", mm(r.p_F_m.x())},
                      {"y", mm(r.p_F_m.y())}, {"theta", round3(r.orientation_rad)}, {"vx", mm(r.v_F_m_s.x())},
                      {"vy", mm(r.v_F_m_s.y())}, {"visibility", round3(r.visibility)}});
  }
  j["robots"] = std::move(robots);
  if (w.kick) {
    const KickEvent& k = *w.kick;
    j["kick"] = {{"x", mm(k.p_F_m.x())}, {"y", mm(k.p_F_m.y())}, {"vx", mm(k.v_F_m_s.x())}, {"vy", mm(k.v_F_m_s.y())},
                 {"chip", k.chip}, {"t_start", k.t_start_s}, {"t_stop", k.t_stop_s},
                 {"stop_x", mm(k.p_stop_F_m.x())}, {"stop_y", mm(k.p_stop_F_m.y())}};
  } else {
    j["kick"] = nullptr;
  }
  json cams = json::array();
  for (const auto& [id, c] : frames) {
    json cb = json::array(), cr = json::array();
    for (const BallDetection& b : c.balls) cb.push_back({mm(b.p_F_m.x()), mm(b.p_F_m.y())});
    for (const RobotDetection& r : c.robots)
      cr.push_back({r.team == Team::kYellow ? "yellow" : "blue", r.id, mm(r.p_F_m.x()), mm(r.p_F_m.y()),
                    std::isfinite(r.orientation_rad) ? round3(r.orientation_rad) : 0.0});
    cams.push_back({{"id", id}, {"t", c.t_capture_s}, {"frame", c.frame_number}, {"balls", std::move(cb)},
                    {"robots", std::move(cr)}});
  }
  j["cameras"] = std::move(cams);
  return j.dump();
}

}  // namespace vigil::view
