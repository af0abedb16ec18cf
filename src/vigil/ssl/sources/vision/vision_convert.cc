#include "vigil/ssl/sources/vision/vision_convert.h"

#include "vigil/core/units.h"

#include <cmath>
#include <initializer_list>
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

namespace {
// The camera centre is the one calibration field every source fills
// meaningfully (grSim's quaternions are placeholders).
CameraCalibration to_camera_calibration(const SSL_GeometryCameraCalibration& c) {
  CameraCalibration cc;
  cc.camera_id = static_cast<int>(c.camera_id());
  if (c.has_derived_camera_world_tx() && c.has_derived_camera_world_ty() && c.has_derived_camera_world_tz()) {
    const Eigen::Vector3d p(mm_to_m(c.derived_camera_world_tx()), mm_to_m(c.derived_camera_world_ty()),
                            mm_to_m(c.derived_camera_world_tz()));
    if (p.allFinite()) cc.p_FC_m = p;
  }
  SslCameraParameters m;
  m.focal_length_px = c.focal_length();
  m.principal_point_px << c.principal_point_x(), c.principal_point_y();
  m.distortion = c.distortion();
  m.q << c.q0(), c.q1(), c.q2(), c.q3();
  m.t_m << mm_to_m(c.tx()), mm_to_m(c.ty()), mm_to_m(c.tz());
  m.image_width_px = static_cast<int>(c.pixel_image_width());
  m.image_height_px = static_cast<int>(c.pixel_image_height());
  cc.model = m;
  return cc;
}
}  // namespace

FieldGeometry to_field_geometry(const RoboCup2014Legacy::Geometry::SSL_GeometryData& in) {
  FieldGeometry g;
  if (in.field().field_length() > 0) g.field_length_m = mm_to_m(in.field().field_length());
  if (in.field().field_width() > 0) g.field_width_m = mm_to_m(in.field().field_width());
  g.boundary_width_m = mm_to_m(in.field().boundary_width());
  if (in.field().goal_width() > 0) g.goal_width_m = mm_to_m(in.field().goal_width());
  if (in.field().goal_depth() > 0) g.goal_depth_m = mm_to_m(in.field().goal_depth());
  for (const SSL_GeometryCameraCalibration& c : in.calib()) g.cameras.push_back(to_camera_calibration(c));
  return g;
}

FieldGeometry to_field_geometry(const SSL_GeometryData& in) {
  FieldGeometry g;
  const SSL_GeometryFieldSize& f = in.field();
  if (f.field_length() > 0) g.field_length_m = mm_to_m(f.field_length());
  if (f.field_width() > 0) g.field_width_m = mm_to_m(f.field_width());
  g.boundary_width_m = mm_to_m(f.boundary_width());
  if (f.goal_width() > 0) g.goal_width_m = mm_to_m(f.goal_width());
  if (f.goal_depth() > 0) g.goal_depth_m = mm_to_m(f.goal_depth());
  if (f.has_ball_radius() && f.ball_radius() > 0) g.ball_radius_m = mm_to_m(f.ball_radius());
  if (f.has_max_robot_radius() && f.max_robot_radius() > 0) g.max_robot_radius_m = mm_to_m(f.max_robot_radius());
  if (f.penalty_area_depth() > 0) g.penalty_area_depth_m = mm_to_m(f.penalty_area_depth());
  if (f.penalty_area_width() > 0) g.penalty_area_width_m = mm_to_m(f.penalty_area_width());
  if (f.center_circle_radius() > 0) g.center_circle_radius_m = mm_to_m(f.center_circle_radius());
  // Markings are only drawn: any that is not finite, or beyond the first
  // 64, is left out rather than trusted.
  auto finite = [](std::initializer_list<double> xs) {
    for (double x : xs)
      if (!std::isfinite(x)) return false;
    return true;
  };
  for (const SSL_FieldLineSegment& l : f.field_lines()) {
    if (g.lines.size() >= FieldGeometry::kMaxMarkings) break;
    if (!finite({l.p1().x(), l.p1().y(), l.p2().x(), l.p2().y(), l.thickness()})) continue;
    g.lines.push_back({Eigen::Vector2d(mm_to_m(l.p1().x()), mm_to_m(l.p1().y())),
                       Eigen::Vector2d(mm_to_m(l.p2().x()), mm_to_m(l.p2().y())), mm_to_m(l.thickness())});
  }
  for (const SSL_FieldCircularArc& a : f.field_arcs()) {
    if (g.arcs.size() >= FieldGeometry::kMaxMarkings) break;
    if (!finite({a.center().x(), a.center().y(), a.radius(), a.a1(), a.a2(), a.thickness()}) || a.radius() < 0) continue;
    g.arcs.push_back({Eigen::Vector2d(mm_to_m(a.center().x()), mm_to_m(a.center().y())), mm_to_m(a.radius()), a.a1(),
                      a.a2(), mm_to_m(a.thickness())});
  }
  for (const SSL_GeometryCameraCalibration& c : in.calib()) g.cameras.push_back(to_camera_calibration(c));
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

void to_detection_frame(const CameraFrame& in, SSL_DetectionFrame& out) {
  out.Clear();
  out.set_frame_number(in.frame_number);
  out.set_t_capture(in.t_capture_s);
  out.set_t_sent(in.t_sent_s);
  out.set_camera_id(static_cast<std::uint32_t>(in.camera_id));
  for (const BallDetection& b : in.balls) {
    SSL_DetectionBall* d = out.add_balls();
    d->set_confidence(static_cast<float>(b.confidence));
    d->set_area(static_cast<std::uint32_t>(b.area_px));
    d->set_x(static_cast<float>(m_to_mm(b.p_F_m.x())));
    d->set_y(static_cast<float>(m_to_mm(b.p_F_m.y())));
    if (!std::isnan(b.z_m)) d->set_z(static_cast<float>(m_to_mm(b.z_m)));
    d->set_pixel_x(0.0f);
    d->set_pixel_y(0.0f);
  }
  for (const RobotDetection& r : in.robots) {
    SSL_DetectionRobot* d = r.team == Team::kYellow ? out.add_robots_yellow() : out.add_robots_blue();
    d->set_confidence(static_cast<float>(r.confidence));
    if (r.id >= 0) d->set_robot_id(static_cast<std::uint32_t>(r.id));
    d->set_x(static_cast<float>(m_to_mm(r.p_F_m.x())));
    d->set_y(static_cast<float>(m_to_mm(r.p_F_m.y())));
    if (!std::isnan(r.orientation_rad)) d->set_orientation(static_cast<float>(r.orientation_rad));
    d->set_pixel_x(0.0f);
    d->set_pixel_y(0.0f);
    d->set_height(150.0f);
  }
}

void to_geometry_data(const FieldGeometry& in, SSL_GeometryData& out) {
  out.Clear();
  SSL_GeometryFieldSize* f = out.mutable_field();
  f->set_field_length(static_cast<std::int32_t>(std::lround(m_to_mm(in.field_length_m))));
  f->set_field_width(static_cast<std::int32_t>(std::lround(m_to_mm(in.field_width_m))));
  f->set_goal_width(1800);
  f->set_goal_depth(180);
  f->set_boundary_width(static_cast<std::int32_t>(std::lround(m_to_mm(in.boundary_width_m))));
  f->set_ball_radius(static_cast<float>(m_to_mm(in.ball_radius_m)));
  f->set_max_robot_radius(static_cast<float>(m_to_mm(in.max_robot_radius_m)));
  auto mm = [](double m) { return static_cast<std::int32_t>(std::lround(m_to_mm(m))); };
  if (in.penalty_area_depth_m > 0) f->set_penalty_area_depth(mm(in.penalty_area_depth_m));
  if (in.penalty_area_width_m > 0) f->set_penalty_area_width(mm(in.penalty_area_width_m));
  if (in.center_circle_radius_m > 0) f->set_center_circle_radius(mm(in.center_circle_radius_m));
  for (const FieldLine& l : in.lines) {
    SSL_FieldLineSegment* o = f->add_field_lines();
    o->set_name("line");
    o->mutable_p1()->set_x(static_cast<float>(m_to_mm(l.p1_m.x())));
    o->mutable_p1()->set_y(static_cast<float>(m_to_mm(l.p1_m.y())));
    o->mutable_p2()->set_x(static_cast<float>(m_to_mm(l.p2_m.x())));
    o->mutable_p2()->set_y(static_cast<float>(m_to_mm(l.p2_m.y())));
    o->set_thickness(static_cast<float>(m_to_mm(l.thickness_m)));
  }
  for (const FieldArc& a : in.arcs) {
    SSL_FieldCircularArc* o = f->add_field_arcs();
    o->set_name("arc");
    o->mutable_center()->set_x(static_cast<float>(m_to_mm(a.center_m.x())));
    o->mutable_center()->set_y(static_cast<float>(m_to_mm(a.center_m.y())));
    o->set_radius(static_cast<float>(m_to_mm(a.radius_m)));
    o->set_a1(static_cast<float>(a.a1_rad));
    o->set_a2(static_cast<float>(a.a2_rad));
    o->set_thickness(static_cast<float>(m_to_mm(a.thickness_m)));
  }
  for (const CameraCalibration& c : in.cameras) {
    SSL_GeometryCameraCalibration* cc = out.add_calib();
    cc->set_camera_id(static_cast<std::uint32_t>(c.camera_id));
    // An ideal camera looking straight down from its centre: R = rotation
    // by pi about x (q = (1, 0, 0, 0) with q3 the scalar), t = -R * centre.
    const Eigen::Vector3d centre = c.p_FC_m.value_or(Eigen::Vector3d(0, 0, 4.0));
    cc->set_focal_length(500.0f);
    cc->set_principal_point_x(390.0f);
    cc->set_principal_point_y(290.0f);
    cc->set_distortion(0.0f);
    cc->set_q0(1.0f);
    cc->set_q1(0.0f);
    cc->set_q2(0.0f);
    cc->set_q3(0.0f);
    cc->set_tx(static_cast<float>(m_to_mm(-centre.x())));
    cc->set_ty(static_cast<float>(m_to_mm(centre.y())));
    cc->set_tz(static_cast<float>(m_to_mm(centre.z())));
    if (c.p_FC_m) {
      cc->set_derived_camera_world_tx(static_cast<float>(m_to_mm(c.p_FC_m->x())));
      cc->set_derived_camera_world_ty(static_cast<float>(m_to_mm(c.p_FC_m->y())));
      cc->set_derived_camera_world_tz(static_cast<float>(m_to_mm(c.p_FC_m->z())));
    }
    cc->set_pixel_image_width(780);
    cc->set_pixel_image_height(580);
    if (c.model) {  // a real calibration replaces the ideal one above
      const SslCameraParameters& m = *c.model;
      cc->set_focal_length(static_cast<float>(m.focal_length_px));
      cc->set_principal_point_x(static_cast<float>(m.principal_point_px.x()));
      cc->set_principal_point_y(static_cast<float>(m.principal_point_px.y()));
      cc->set_distortion(static_cast<float>(m.distortion));
      cc->set_q0(static_cast<float>(m.q[0]));
      cc->set_q1(static_cast<float>(m.q[1]));
      cc->set_q2(static_cast<float>(m.q[2]));
      cc->set_q3(static_cast<float>(m.q[3]));
      cc->set_tx(static_cast<float>(m_to_mm(m.t_m.x())));
      cc->set_ty(static_cast<float>(m_to_mm(m.t_m.y())));
      cc->set_tz(static_cast<float>(m_to_mm(m.t_m.z())));
      cc->set_pixel_image_width(static_cast<std::uint32_t>(m.image_width_px));
      cc->set_pixel_image_height(static_cast<std::uint32_t>(m.image_height_px));
    }
  }
  if (in.has_ball_models) {
    auto* s = out.mutable_models()->mutable_straight_two_phase();
    s->set_acc_slide(in.straight.acc_slide_m_s2);
    s->set_acc_roll(in.straight.acc_roll_m_s2);
    s->set_k_switch(in.straight.k_switch);
    auto* c = out.mutable_models()->mutable_chip_fixed_loss();
    c->set_damping_xy_first_hop(in.chip.damping_xy_first_hop);
    c->set_damping_xy_other_hops(in.chip.damping_xy_other_hops);
    c->set_damping_z(in.chip.damping_z);
  }
}

}  // namespace vigil::ssl
