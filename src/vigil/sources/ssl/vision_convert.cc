#include "vigil/sources/ssl/vision_convert.h"

#include "vigil/common/units.h"

#include <cmath>
#include <limits>

namespace vigil::ssl {

void to_camera_frame(const SSL_DetectionFrame& in, double t_receive_s, CameraFrame& out) {
  out.camera_id = static_cast<int>(in.camera_id());
  out.frame_number = in.frame_number();
  out.t_capture_s = in.t_capture();
  out.t_sent_s = in.t_sent();
  out.t_receive_s = t_receive_s;
  out.balls.clear();
  out.robots.clear();
  for (const SSL_DetectionBall& b : in.balls()) {
    BallDetection d;
    d.p_F_m << mm_to_m(b.x()), mm_to_m(b.y());
    d.confidence = b.confidence();
    d.z_m = b.has_z() ? mm_to_m(b.z()) : std::numeric_limits<double>::quiet_NaN();
    d.area_px = b.area();
    out.balls.push_back(d);
  }
  auto add_robots = [&](const auto& robots, Team team) {
    for (const SSL_DetectionRobot& r : robots) {
      RobotDetection d;
      d.team = team;
      // A missing id is not a robot we can track; the core counts it.
      d.id = r.has_robot_id() ? static_cast<int>(r.robot_id()) : -1;
      d.p_F_m << mm_to_m(r.x()), mm_to_m(r.y());
      d.orientation_rad = r.has_orientation() ? r.orientation() : std::numeric_limits<double>::quiet_NaN();
      d.confidence = r.confidence();
      out.robots.push_back(d);
    }
  };
  add_robots(in.robots_yellow(), Team::kYellow);
  add_robots(in.robots_blue(), Team::kBlue);
}

FieldGeometry to_field_geometry(const SSL_GeometryData& in) {
  FieldGeometry g;
  const SSL_GeometryFieldSize& f = in.field();
  if (f.field_length() > 0) g.field_length_m = mm_to_m(f.field_length());
  if (f.field_width() > 0) g.field_width_m = mm_to_m(f.field_width());
  g.boundary_width_m = mm_to_m(f.boundary_width());
  if (f.has_ball_radius() && f.ball_radius() > 0) g.ball_radius_m = mm_to_m(f.ball_radius());
  if (f.has_max_robot_radius() && f.max_robot_radius() > 0) g.max_robot_radius_m = mm_to_m(f.max_robot_radius());
  for (const SSL_GeometryCameraCalibration& c : in.calib()) {
    CameraCalibration cc;
    cc.camera_id = static_cast<int>(c.camera_id());
    if (c.has_derived_camera_world_tx() && c.has_derived_camera_world_ty() && c.has_derived_camera_world_tz()) {
      const Eigen::Vector3d p(mm_to_m(c.derived_camera_world_tx()), mm_to_m(c.derived_camera_world_ty()),
                              mm_to_m(c.derived_camera_world_tz()));
      if (p.allFinite()) cc.p_FC_m = p;
    }
    g.cameras.push_back(cc);
  }
  if (in.has_models()) {
    const SSL_GeometryModels& m = in.models();
    if (m.has_straight_two_phase()) {
      const auto& s = m.straight_two_phase();
      if (s.acc_slide() < 0 && s.acc_roll() < 0 && s.k_switch() > 0 && s.k_switch() <= 1) {
        g.straight = {s.acc_slide(), s.acc_roll(), s.k_switch()};
        g.has_ball_models = true;
      }
    }
    if (m.has_chip_fixed_loss()) {
      const auto& c = m.chip_fixed_loss();
      g.chip = {c.damping_xy_first_hop(), c.damping_xy_other_hops(), c.damping_z()};
      g.has_ball_models = true;
    }
  }
  return g;
}

}  // namespace vigil::ssl
