#include "vigil/sim/ssl_scenario.h"

#include "vigil/filters/ball_motion.h"
#include "vigil/world/ball_robot_contact.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace vigil::sim {
namespace {

constexpr double kFieldHalfLength_m = 6.0, kFieldHalfWidth_m = 4.5;
constexpr double kCameraHeight_m = 4.0;
constexpr double kOverlap_m = 0.2;
constexpr double kBallRadius_m = 0.0215;

struct SimRobot {
  Team team;
  int id;
  RobotBody body;
  Eigen::Vector2d waypoint;
  double heading_target;
};

struct SimCamera {
  int id;
  Eigen::Vector3d p_FC_m;
  Eigen::Vector2d min_m, max_m;  // ground area it sees
  int phase;                     // which sub-step of a frame it captures at
};

struct FalseBurst {
  int camera;
  Eigen::Vector2d p_m;
  int frames_left;
};

class World {
 public:
  explicit World(const ScenarioOptions& o) : o_(o), rng_(o.seed) {
    const bool unsynced = o.name == "match";
    const double hx = kFieldHalfLength_m / 2.0, hy = kFieldHalfWidth_m / 2.0;
    const int signs[4][2] = {{1, 1}, {1, -1}, {-1, -1}, {-1, 1}};  // grSim's quadrant order
    for (int c = 0; c < 4; ++c) {
      SimCamera cam;
      cam.id = c;
      cam.p_FC_m = Eigen::Vector3d(signs[c][0] * hx, signs[c][1] * hy, kCameraHeight_m);
      const double mx = kFieldHalfLength_m + 0.7, my = kFieldHalfWidth_m + 0.7;
      cam.min_m = Eigen::Vector2d(signs[c][0] > 0 ? -kOverlap_m : -mx, signs[c][1] > 0 ? -kOverlap_m : -my);
      cam.max_m = Eigen::Vector2d(signs[c][0] > 0 ? mx : kOverlap_m, signs[c][1] > 0 ? my : kOverlap_m);
      cam.phase = unsynced ? c : 0;
      cameras_.push_back(cam);
    }
    for (int team = 0; team < 2; ++team) {
      for (int id = 0; id < o.robots_per_team; ++id) {
        SimRobot r{static_cast<Team>(team), id, {}, random_point(0.3), 0.0};
        r.body.p_F_m = random_point(0.3);
        r.body.theta_rad = uniform(-kPi(), kPi());
        r.heading_target = r.body.theta_rad;
        robots_.push_back(r);
      }
    }
    ball_p_ = random_point(1.0);
    next_kick_s_ = 0.5 + exponential(o.kick_interval_s);
  }

  SimOutput run(const std::function<void(double)>& progress) {
    SimOutput out;
    out.geometry = geometry();
    const int substeps = 4;
    const double dt = 1.0 / (o_.fps * substeps);
    const long frames = static_cast<long>(o_.duration_s * o_.fps);
    for (long k = 0; k < frames; ++k) {
      for (int sub = 0; sub < substeps; ++sub) {
        const double t = (k * substeps + sub) * dt;
        bool captured = false;
        for (const SimCamera& cam : cameras_) {
          if (cam.phase != sub) continue;
          capture(cam, static_cast<std::uint32_t>(k), t, out);
          captured = true;
        }
        if (captured) record_truth(static_cast<std::uint32_t>(k), o_.unix_epoch_s + t, out.truth);
        step(t, dt);
      }
      if (progress && k % 600 == 0) progress(static_cast<double>(k) / frames);
    }
    std::stable_sort(out.packets.begin(), out.packets.end(),
                     [](const SimPacket& a, const SimPacket& b) { return a.receive_time_ns < b.receive_time_ns; });
    if (progress) progress(1.0);
    return out;
  }

 private:
  static double kPi() { return 3.141592653589793; }
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  double normal(double s) { return s > 0 ? std::normal_distribution<double>(0.0, s)(rng_) : 0.0; }
  double exponential(double mean) { return std::exponential_distribution<double>(1.0 / mean)(rng_); }
  bool chance(double p) { return p > 0 && uniform(0.0, 1.0) < p; }
  Eigen::Vector2d random_point(double margin) {
    return {uniform(-kFieldHalfLength_m + margin, kFieldHalfLength_m - margin),
            uniform(-kFieldHalfWidth_m + margin, kFieldHalfWidth_m - margin)};
  }

  FieldGeometry geometry() const {
    FieldGeometry g;
    g.field_length_m = 2 * kFieldHalfLength_m;
    g.field_width_m = 2 * kFieldHalfWidth_m;
    for (const SimCamera& c : cameras_) g.cameras.push_back(CameraCalibration{c.id, c.p_FC_m});
    g.straight = o_.published_ball;
    g.has_ball_models = true;
    return g;
  }

  std::vector<RobotBody> bodies() const {
    std::vector<RobotBody> b;
    for (const SimRobot& r : robots_) b.push_back(r.body);
    return b;
  }

  void step(double t, double dt) {
    // Robots: accelerate towards the waypoint, slow down on arrival.
    for (SimRobot& r : robots_) {
      Eigen::Vector2d to = r.waypoint - r.body.p_F_m;
      if (to.norm() < 0.1) {
        r.waypoint = random_point(0.3);
        r.heading_target = uniform(-kPi(), kPi());
        to = r.waypoint - r.body.p_F_m;
      }
      const double v_want = std::min(o_.robot_max_speed_m_s, std::sqrt(2.0 * o_.robot_accel_m_s2 * to.norm()));
      Eigen::Vector2d dv = to.normalized() * v_want - r.body.v_F_m_s;
      const double max_dv = o_.robot_accel_m_s2 * dt;
      if (dv.norm() > max_dv) dv *= max_dv / dv.norm();
      r.body.v_F_m_s += dv;
      r.body.p_F_m += r.body.v_F_m_s * dt;
      const double dh = std::remainder(r.heading_target - r.body.theta_rad, 2 * kPi());
      r.body.omega_rad_s = std::clamp(3.0 * dh, -4.0, 4.0);
      r.body.theta_rad = std::remainder(r.body.theta_rad + r.body.omega_rad_s * dt, 2 * kPi());
    }
    // Ball: kicks, rolling, bounces off robots, placement when out.
    if (t >= next_kick_s_ && ball_v_.norm() < 0.3 && !out_of_field()) {
      const SimRobot& target = robots_[static_cast<std::size_t>(uniform(0, robots_.size() - 1e-9))];
      const Eigen::Vector2d dir = (target.body.p_F_m - ball_p_).normalized();
      const double speed = uniform(o_.kick_speed_min_m_s, o_.kick_speed_max_m_s);
      ball_v_ = dir * speed;
      ball_s_kick_ = speed;
      next_kick_s_ = t + 0.5 + exponential(o_.kick_interval_s);
    }
    const Eigen::Vector2d p0 = ball_p_;
    const Eigen::Vector2d v0 = ball_v_;
    const BallMotion m = advance_ball(ball_p_, ball_v_, dt, o_.true_ball, ball_s_kick_);
    ball_p_ = m.p_m;
    ball_v_ = m.v_m_s;
    ContactOptions contact;
    contact.restitution = o_.robot_restitution;
    const std::vector<RobotBody> b = bodies();
    if (auto bounce = bounce_off_robots(p0, ball_p_, v0, b, contact)) {
      ball_p_ = bounce->p_m;
      ball_v_ = bounce->v_m_s;
      ball_s_kick_ = ball_v_.norm();
    }
    // A robot driving into a resting ball pushes it out of its hull.
    for (const RobotBody& r : b) {
      const Eigen::Vector2d d = ball_p_ - r.p_F_m;
      const double reach = contact.robot_radius_m + kBallRadius_m;
      if (d.norm() < reach && d.norm() > 1e-9) {
        ball_p_ = r.p_F_m + d.normalized() * reach;
        const double vn = (ball_v_ - r.v_F_m_s).dot(d.normalized());
        if (vn < 0) ball_v_ -= (1.0 + o_.robot_restitution) * vn * d.normalized();
        ball_s_kick_ = std::max(ball_s_kick_, ball_v_.norm());
      }
    }
    if (out_of_field()) {
      if (out_since_s_ < 0) out_since_s_ = t;
      if (t - out_since_s_ > 1.0) {  // the referee places it back
        ball_p_ = random_point(1.0);
        ball_v_.setZero();
        out_since_s_ = -1;
      }
    } else {
      out_since_s_ = -1;
    }
  }

  bool out_of_field() const {
    return std::abs(ball_p_.x()) > kFieldHalfLength_m + 0.2 || std::abs(ball_p_.y()) > kFieldHalfWidth_m + 0.2;
  }

  static bool sees(const SimCamera& c, const Eigen::Vector2d& p) {
    return (p.array() >= c.min_m.array()).all() && (p.array() <= c.max_m.array()).all();
  }

  void capture(const SimCamera& cam, std::uint32_t frame, double t, SimOutput& out) {
    SimPacket pkt;
    CameraFrame& f = pkt.frame;
    f.camera_id = cam.id;
    f.frame_number = frame;
    f.t_capture_s = o_.unix_epoch_s + t + normal(o_.capture_jitter_s);
    f.t_sent_s = f.t_capture_s + 0.002;
    for (const SimRobot& r : robots_) {
      if (!sees(cam, r.body.p_F_m) || chance(o_.robot_vanish_p)) continue;
      RobotDetection d;
      d.team = r.team;
      d.id = r.id;
      d.p_F_m = r.body.p_F_m + Eigen::Vector2d(normal(o_.noise_xy_m), normal(o_.noise_xy_m));
      d.orientation_rad = std::remainder(r.body.theta_rad + normal(o_.noise_angle_rad), 2 * kPi());
      d.confidence = uniform(0.85, 1.0);
      f.robots.push_back(d);
    }
    const std::vector<RobotBody> b = bodies();
    ContactOptions contact;
    if (sees(cam, ball_p_) && !chance(o_.ball_vanish_p) && !hidden_by_robot(ball_p_, cam.p_FC_m, b, contact)) {
      BallDetection d;
      d.p_F_m = ball_p_ + Eigen::Vector2d(normal(o_.noise_xy_m), normal(o_.noise_xy_m));
      d.confidence = uniform(0.85, 1.0);
      d.area_px = 80;
      f.balls.push_back(d);
    }
    // False balls: short bursts at random places, one camera each.
    if (chance(o_.false_ball_rate_hz / o_.fps / cameras_.size()))
      bursts_.push_back(FalseBurst{cam.id, random_point(0.0), 1 + static_cast<int>(exponential(o_.false_ball_burst_frames))});
    for (FalseBurst& fb : bursts_) {
      if (fb.camera != cam.id || fb.frames_left <= 0) continue;
      --fb.frames_left;
      BallDetection d;
      d.p_F_m = fb.p_m + Eigen::Vector2d(normal(o_.noise_xy_m), normal(o_.noise_xy_m));
      d.confidence = uniform(0.3, 0.9);
      d.area_px = 40;
      f.balls.push_back(d);
    }
    std::erase_if(bursts_, [](const FalseBurst& fb) { return fb.frames_left <= 0; });
    const double arrival = f.t_capture_s + o_.latency_s + uniform(0.0, o_.latency_jitter_s);
    pkt.receive_time_ns = static_cast<TimeNs>(std::llround(arrival * 1e9));
    out.packets.push_back(pkt);
    if (chance(o_.duplicate_packet_p)) {
      pkt.receive_time_ns += 100000;  // the second sender's copy, 0.1 ms later
      out.packets.push_back(pkt);
    }
  }

  void record_truth(std::uint32_t frame, double t, GroundTruth& truth) const {
    BallTruth bt;
    bt.frame_number = frame;
    bt.t_s = t;
    bt.p_m << ball_p_, kBallRadius_m;
    bt.v_m_s << ball_v_, 0.0;
    truth.balls.push_back(bt);
    for (const SimRobot& r : robots_) {
      RobotTruth rt;
      rt.frame_number = frame;
      rt.t_s = t;
      rt.team = r.team;
      rt.id = r.id;
      rt.p_m = r.body.p_F_m;
      rt.orientation_rad = r.body.theta_rad;
      rt.v_m_s = r.body.v_F_m_s;
      truth.robots.push_back(rt);
    }
  }

  ScenarioOptions o_;
  std::mt19937_64 rng_;
  std::vector<SimCamera> cameras_;
  std::vector<SimRobot> robots_;
  std::vector<FalseBurst> bursts_;
  Eigen::Vector2d ball_p_ = Eigen::Vector2d::Zero(), ball_v_ = Eigen::Vector2d::Zero();
  double ball_s_kick_ = 0.0;
  double next_kick_s_ = 0.0;
  double out_since_s_ = -1.0;
};

}  // namespace

std::vector<std::string> scenario_names() { return {"match", "passes", "false-balls", "occlusion", "lossy"}; }

ScenarioOptions scenario(const std::string& name, std::uint64_t seed, double duration_s) {
  ScenarioOptions o;
  o.name = name;
  o.seed = seed;
  o.duration_s = duration_s;
  if (name == "match") {  // everything at once, cameras not synchronised
    o.robots_per_team = 8;
    o.ball_vanish_p = 0.05;
    o.robot_vanish_p = 0.02;
    o.false_ball_rate_hz = 0.5;
    o.duplicate_packet_p = 0.01;
  } else if (name == "passes") {
  } else if (name == "false-balls") {
    o.false_ball_rate_hz = 3.0;
    o.false_ball_burst_frames = 6;
  } else if (name == "occlusion") {  // crowded: the ball often under or behind robots
    o.robots_per_team = 11;
    o.kick_speed_max_m_s = 3.0;
  } else if (name == "lossy") {
    o.ball_vanish_p = 0.5;
    o.robot_vanish_p = 0.1;
  } else {
    std::string known;
    for (const auto& n : scenario_names()) known += " " + n;
    throw std::invalid_argument("unknown scenario '" + name + "'; known:" + known);
  }
  return o;
}

SimOutput run_scenario(const ScenarioOptions& o, const std::function<void(double)>& progress) {
  World w(o);
  return w.run(progress);
}

}  // namespace vigil::sim
