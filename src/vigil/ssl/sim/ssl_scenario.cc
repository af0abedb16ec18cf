#include "vigil/ssl/sim/ssl_scenario.h"

#include "vigil/core/units.h"
#include "vigil/ssl/filters/ball_motion.h"
#include "vigil/ssl/sim/ball_flight.h"
#include "vigil/core/sim_random.h"
#include "vigil/ssl/world/ball_robot_contact.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>

namespace vigil::sim {
namespace {

constexpr double kBallRadius_m = 0.0215;
constexpr double kFloorMargin_m = 0.7;  // around the field (ssl-wire.md, 4)
constexpr double kOverlap_m = 0.2;      // grSim's overlap between cameras
constexpr double kWallHeight_m = 0.1;   // the boundary wall at the floor's edge

struct SimRobot {
  Team team;
  int id;
  RobotBody body;
  Eigen::Vector2d waypoint;
  double heading_target;
};

struct SimCamera {
  int id;
  SslCameraModel model;
  double ball_noise_px, robot_noise_px;
  int phase;  // which sub-step of a frame it captures at
  double clock_offset_s = 0.0;  // its clock minus the true time
};

struct FalseBurst {
  int camera;
  Eigen::Vector2d pixel;  // where in that camera's image
  int frames_left;
};

// Whether a robot (a cylinder) stands between the camera and the ball: the
// line of sight from the ball centre is inside robot height for a fraction
// of its horizontal run, and hides the ball if that stretch passes within a
// robot's radius. A ball above the robots is never hidden.
bool hidden(const Eigen::Vector3d& ball_m, const Eigen::Vector3d& camera_m, const std::vector<RobotBody>& robots,
            const ContactOptions& o) {
  const double rise = camera_m.z() - ball_m.z();
  if (rise <= 0.0 || ball_m.z() >= o.robot_height_m) return false;
  const double f = std::clamp((o.robot_height_m - ball_m.z()) / rise, 0.0, 1.0);
  const Eigen::Vector2d a = ball_m.head<2>();
  const Eigen::Vector2d ab = f * (camera_m.head<2>() - a);
  for (const RobotBody& r : robots) {
    const double s = ab.squaredNorm() > 0 ? std::clamp((r.p_F_m - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    if ((a + s * ab - r.p_F_m).norm() < o.robot_radius_m) return true;
  }
  return false;
}

class World {
 public:
  explicit World(const ScenarioOptions& o)
      : o_(o),
        rng_(o.seed),
        loss_rng_(loss_seed(o.seed)),
        half_length_m_(o.field_length_m / 2),
        half_width_m_(o.field_width_m / 2) {
    const bool unsynced = o.name == "match";
    int index = 0;
    for (const RigCamera& rc : scenario_cameras(o)) {
      const SslCameraModel model(rc.parameters);
      SplitMix64 clock(mix_seed(o.seed, 0xC10C0000u + static_cast<std::uint64_t>(rc.camera_id)));
      cameras_.push_back(SimCamera{rc.camera_id, model, pixel_noise_px(o, model, kBallRadius_m),
                                   pixel_noise_px(o, model, o.robot_height_m), unsynced ? index % kSubsteps : 0,
                                   o.camera_clock_offset_s * clock.uniform(-1.0, 1.0)});
      ++index;
    }
    flight_.ball_radius_m = kBallRadius_m;
    flight_.gravity_m_s2 = kGravity_m_s2;
    for (int team = 0; team < 2; ++team) {
      for (int id = 0; id < o.robots_per_team; ++id) {
        SimRobot r{static_cast<Team>(team), id, {}, random_point(0.3), 0.0};
        r.body.p_F_m = random_point(0.3);
        r.body.theta_rad = uniform(-kPi(), kPi());
        r.heading_target = r.body.theta_rad;
        robots_.push_back(r);
      }
    }
    ball_.p_m << random_point(1.0), kBallRadius_m;
    next_kick_s_ = 0.5 + exponential(o.kick_interval_s);
  }

  SimOutput run(const std::function<void(double)>& progress) {
    SimOutput out;
    out.geometry = geometry();
    const double dt = 1.0 / (o_.fps * kSubsteps);
    const long frames = static_cast<long>(o_.duration_s * o_.fps);
    for (long k = 0; k < frames; ++k) {
      for (int sub = 0; sub < kSubsteps; ++sub) {
        const double t = (k * kSubsteps + sub) * dt;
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
  static constexpr int kSubsteps = 4;
  static double kPi() { return vigil::kPi; }
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  double normal(double s) { return s > 0 ? std::normal_distribution<double>(0.0, s)(rng_) : 0.0; }
  double exponential(double mean) { return std::exponential_distribution<double>(1.0 / mean)(rng_); }
  bool chance(double p) { return p > 0 && uniform(0.0, 1.0) < p; }
  // Vanishing detections draw from their own generator, so that turning
  // loss on or off leaves the world and its noise exactly as they were.
  static std::uint64_t loss_seed(std::uint64_t seed) {
    std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), 0x1055u};
    std::uint32_t w[2];
    seq.generate(w, w + 2);
    return (static_cast<std::uint64_t>(w[0]) << 32) | w[1];
  }
  bool lost(double p) { return p > 0 && std::uniform_real_distribution<double>(0.0, 1.0)(loss_rng_) < p; }
  Eigen::Vector2d random_point(double margin) {
    return {uniform(-half_length_m_ + margin, half_length_m_ - margin),
            uniform(-half_width_m_ + margin, half_width_m_ - margin)};
  }

  FieldGeometry geometry() const {
    FieldGeometry g;
    g.field_length_m = o_.field_length_m;
    g.field_width_m = o_.field_width_m;
    // Where the wall stands, unless told to publish otherwise.
    g.boundary_width_m = o_.published_boundary_width_m >= 0 ? o_.published_boundary_width_m : kFloorMargin_m;
    // The rules' penalty areas: Division A's on a 12 m field, B's otherwise.
    const bool division_a = o_.field_length_m >= 11.0;
    g.penalty_area_depth_m = division_a ? 1.8 : 1.0;
    g.penalty_area_width_m = division_a ? 3.6 : 2.0;
    g.center_circle_radius_m = 0.5;
    for (const SimCamera& c : cameras_)
      g.cameras.push_back(CameraCalibration{c.id, c.model.centre_F_m(), c.model.parameters()});
    g.straight = o_.published_ball;
    g.chip = o_.published_chip;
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
    // Ball: kicks and chips, flight, rolling, bounces off robots, placement
    // when out.
    if (t >= next_kick_s_ && !ball_.airborne && ball_.v_m_s.head<2>().norm() < 0.3 && !out_of_field()) {
      const SimRobot& target = robots_[static_cast<std::size_t>(uniform(0, robots_.size() - 1e-9))];
      const Eigen::Vector2d dir = (target.body.p_F_m - ball_.p_m.head<2>()).normalized();
      if (chance(o_.chip_share)) {
        const double speed = uniform(o_.chip_speed_min_m_s, o_.chip_speed_max_m_s);
        const double angle = uniform(o_.chip_angle_min_rad, o_.chip_angle_max_rad);
        ball_.v_m_s << dir * speed * std::cos(angle), speed * std::sin(angle);
        ball_.airborne = true;
        ball_.hops = 0;
        ball_s_kick_ = 0.0;  // after its last hop the chipped ball rolls
      } else {
        const double speed = uniform(o_.kick_speed_min_m_s, o_.kick_speed_max_m_s);
        ball_.v_m_s << dir * speed, 0.0;
        ball_s_kick_ = speed;
      }
      next_kick_s_ = t + 0.5 + exponential(o_.kick_interval_s);
    }
    const Eigen::Vector2d p0 = ball_.p_m.head<2>();
    const Eigen::Vector2d v0 = ball_.v_m_s.head<2>();
    double roll_s = dt;
    if (ball_.airborne) roll_s = fly(ball_, dt, o_.true_chip, flight_);
    if (!ball_.airborne && roll_s > 0.0) {
      const BallMotion m = advance_ball(ball_.p_m.head<2>(), ball_.v_m_s.head<2>(), roll_s, o_.true_ball, ball_s_kick_);
      ball_.p_m.head<2>() = m.p_m;
      ball_.v_m_s.head<2>() = m.v_m_s;
    }
    ContactOptions contact;
    contact.restitution = o_.robot_restitution;
    contact.robot_height_m = o_.robot_height_m;
    const std::vector<RobotBody> b = bodies();
    // Robots only stop a ball that is not above them.
    const bool low = ball_.p_m.z() - kBallRadius_m < contact.robot_height_m;
    if (low) {
      if (auto bounce = bounce_off_robots(p0, ball_.p_m.head<2>(), v0, b, contact)) {
        ball_.p_m.head<2>() = bounce->p_m;
        ball_.v_m_s.head<2>() = bounce->v_m_s;
        if (!ball_.airborne) ball_s_kick_ = bounce->v_m_s.norm();
      }
      // A robot driving into a resting ball pushes it out of its hull.
      for (const RobotBody& r : b) {
        const Eigen::Vector2d d = ball_.p_m.head<2>() - r.p_F_m;
        const double reach = contact.robot_radius_m + kBallRadius_m;
        if (d.norm() < reach && d.norm() > 1e-9) {
          ball_.p_m.head<2>() = r.p_F_m + d.normalized() * reach;
          const Eigen::Vector2d v = ball_.v_m_s.head<2>();
          const double vn = (v - r.v_F_m_s).dot(d.normalized());
          if (vn < 0) ball_.v_m_s.head<2>() = v - (1.0 + o_.robot_restitution) * vn * d.normalized();
          if (!ball_.airborne) ball_s_kick_ = std::max(ball_s_kick_, ball_.v_m_s.head<2>().norm());
        }
      }
    }
    // The boundary wall keeps a low ball on the floor, in the cameras' view,
    // until the referee fetches it.
    if (ball_.p_m.z() - kBallRadius_m < kWallHeight_m) {
      const double wall[2] = {half_length_m_ + kFloorMargin_m - kBallRadius_m,
                              half_width_m_ + kFloorMargin_m - kBallRadius_m};
      for (int a = 0; a < 2; ++a) {
        if (std::abs(ball_.p_m[a]) <= wall[a]) continue;
        const double side = ball_.p_m[a] > 0 ? 1.0 : -1.0;
        ball_.p_m[a] = side * wall[a];
        const double vn = ball_.v_m_s[a] * side;
        if (vn > 0) {
          ball_.v_m_s[a] *= -o_.wall_restitution;
          ball_.v_m_s[1 - a] *= o_.wall_tangential_keep;
          // A rolling ball climbs the wall on its spin and hops off it.
          const double vz = o_.wall_hop_per_speed * vn;
          if (!ball_.airborne && vz * vz > 2.0 * kGravity_m_s2 * flight_.min_hop_height_m) {
            ball_.v_m_s.z() = vz;
            ball_.airborne = true;
            ball_.hops = 0;
          }
        }
        if (!ball_.airborne) ball_s_kick_ = ball_.v_m_s.head<2>().norm();
      }
    }
    if (out_of_field()) {
      if (out_since_s_ < 0) out_since_s_ = t;
      if (t - out_since_s_ > 1.0) {  // the referee places it back
        ball_ = FlyingBall{};
        ball_.p_m << random_point(1.0), kBallRadius_m;
        out_since_s_ = -1;
      }
    } else {
      out_since_s_ = -1;
    }
  }

  bool out_of_field() const {
    return std::abs(ball_.p_m.x()) > half_length_m_ + 0.2 || std::abs(ball_.p_m.y()) > half_width_m_ + 0.2;
  }

  // SSL-Vision's path from an object to a detection: its true centre into
  // the image, pixel noise, dropped outside the image, the noisy pixel back
  // onto the plane of the assumed height.
  std::optional<Eigen::Vector2d> observe(const SimCamera& cam, const Eigen::Vector3d& p_m, double assumed_z_m,
                                         double sigma_px) {
    const std::optional<Eigen::Vector2d> pixel = cam.model.project(p_m);
    if (!pixel) return std::nullopt;
    const Eigen::Vector2d noisy = *pixel + Eigen::Vector2d(normal(sigma_px), normal(sigma_px));
    if (!cam.model.in_image(noisy)) return std::nullopt;
    const std::optional<Eigen::Vector3d> on_plane = cam.model.back_project(noisy, assumed_z_m);
    if (!on_plane) return std::nullopt;
    return on_plane->head<2>();
  }

  void capture(const SimCamera& cam, std::uint32_t frame, double t, SimOutput& out) {
    SimPacket pkt;
    CameraFrame& f = pkt.frame;
    f.camera_id = cam.id;
    f.frame_number = frame;
    const double true_capture_s = o_.unix_epoch_s + t + normal(o_.capture_jitter_s);
    f.t_capture_s = true_capture_s + cam.clock_offset_s;
    f.t_sent_s = f.t_capture_s + 0.002;
    for (const SimRobot& r : robots_) {
      const Eigen::Vector3d centre(r.body.p_F_m.x(), r.body.p_F_m.y(), o_.robot_height_m);
      const std::optional<Eigen::Vector2d> seen = observe(cam, centre, o_.robot_height_m, cam.robot_noise_px);
      if (!seen) continue;
      RobotDetection d;
      d.team = r.team;
      d.id = r.id;
      d.p_F_m = *seen;
      d.orientation_rad = std::remainder(r.body.theta_rad + normal(o_.noise_angle_rad), 2 * kPi());
      d.confidence = uniform(0.85, 1.0);
      // Decided last, once every draw of the world's generator is made.
      if (!lost(o_.robot_vanish_p)) f.robots.push_back(d);
    }
    const std::vector<RobotBody> b = bodies();
    ContactOptions contact;
    contact.robot_height_m = o_.robot_height_m;
    const double ball_plane_z_m = o_.report_ball_height ? ball_.p_m.z() : kBallRadius_m;
    const std::optional<Eigen::Vector2d> seen = observe(cam, ball_.p_m, ball_plane_z_m, cam.ball_noise_px);
    if (seen && !hidden(ball_.p_m, cam.model.centre_F_m(), b, contact)) {
      BallDetection d;
      d.p_F_m = *seen;
      if (o_.report_ball_height) d.z_m = ball_.p_m.z();
      d.confidence = uniform(0.85, 1.0);
      // The blob of a 43 mm ball at that distance.
      const double range_m = (ball_.p_m - cam.model.centre_F_m()).norm();
      const double radius_px = cam.model.parameters().focal_length_px * kBallRadius_m / range_m;
      d.area_px = std::round(kPi() * radius_px * radius_px);
      if (!lost(o_.ball_vanish_p)) f.balls.push_back(d);
    }
    // False balls: short bursts at random places of one camera's image.
    if (chance(o_.false_ball_rate_hz / o_.fps / cameras_.size())) {
      const SslCameraParameters& p = cam.model.parameters();
      const Eigen::Vector2d pixel(uniform(0.0, p.image_width_px - 1.0), uniform(0.0, p.image_height_px - 1.0));
      bursts_.push_back(FalseBurst{cam.id, pixel, 1 + static_cast<int>(exponential(o_.false_ball_burst_frames))});
    }
    for (FalseBurst& fb : bursts_) {
      if (fb.camera != cam.id || fb.frames_left <= 0) continue;
      --fb.frames_left;
      const Eigen::Vector2d noisy = fb.pixel + Eigen::Vector2d(normal(cam.ball_noise_px), normal(cam.ball_noise_px));
      const std::optional<Eigen::Vector3d> on_plane = cam.model.back_project(noisy, kBallRadius_m);
      if (!on_plane) continue;
      BallDetection d;
      d.p_F_m = on_plane->head<2>();
      d.confidence = uniform(0.3, 0.9);
      d.area_px = 40;
      f.balls.push_back(d);
    }
    std::erase_if(bursts_, [](const FalseBurst& fb) { return fb.frames_left <= 0; });
    const double arrival = true_capture_s + o_.latency_s + uniform(0.0, o_.latency_jitter_s);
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
    bt.p_m = ball_.p_m;
    bt.v_m_s = ball_.v_m_s;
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
  std::mt19937_64 loss_rng_;
  std::vector<SimCamera> cameras_;
  std::vector<SimRobot> robots_;
  std::vector<FalseBurst> bursts_;
  double half_length_m_, half_width_m_;
  FlyingBall ball_;  // on the floor (z = radius) unless airborne
  FlightOptions flight_;
  double ball_s_kick_ = 0.0;
  double next_kick_s_ = 0.0;
  double out_since_s_ = -1.0;
};

}  // namespace

std::vector<std::string> scenario_names() { return {"match", "passes", "chips", "false-balls", "occlusion", "lossy"}; }

std::vector<RigCamera> scenario_cameras(const ScenarioOptions& o) {
  RigLayout g;
  g.floor_length_m = o.field_length_m + 2 * kFloorMargin_m;
  g.floor_width_m = o.field_width_m + 2 * kFloorMargin_m;
  g.columns = o.camera_columns;
  g.rows = o.camera_rows;
  g.height_m = o.camera_height_m;
  g.overlap_m = kOverlap_m;
  g.see_up_to_height_m = o.robot_height_m;
  g.distortion = o.lens_distortion;
  g.width_px = o.image_width_px;
  g.height_px = o.image_height_px;
  return overhead_rig(g);
}

double pixel_noise_px(const ScenarioOptions& o, const SslCameraModel& camera, double height_m) {
  return o.noise_xy_m * camera.parameters().focal_length_px / (camera.centre_F_m().z() - height_m);
}

ScenarioOptions scenario(const std::string& name, std::uint64_t seed, double duration_s) {
  ScenarioOptions o;
  o.name = name;
  o.seed = seed;
  o.duration_s = duration_s;
  if (name == "match") {  // everything at once on a Division A rig, cameras not synchronised
    o.robots_per_team = 8;
    o.camera_columns = 4;
    o.chip_share = 0.25;
    o.ball_vanish_p = 0.05;
    o.robot_vanish_p = 0.02;
    o.false_ball_rate_hz = 0.5;
    o.duplicate_packet_p = 0.01;
  } else if (name == "passes") {
  } else if (name == "chips") {  // every kick a chip: flights, hops, then rolling
    o.chip_share = 1.0;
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
