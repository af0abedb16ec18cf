// The decoder turns both wrapper generations into the same SI measurements,
// and counts what does not parse.
#include "vigil/ssl/pipeline/vision_decoder.h"

#include <gtest/gtest.h>

namespace vigil {
namespace {

template <typename Wrapper>
void fill(Wrapper& w) {
  SSL_DetectionFrame* d = w.mutable_detection();
  d->set_frame_number(7);
  d->set_t_capture(12.5);
  d->set_t_sent(12.51);
  d->set_camera_id(3);
  SSL_DetectionBall* b = d->add_balls();
  b->set_confidence(0.9f);
  b->set_x(1500.0f);
  b->set_y(-250.0f);
  b->set_pixel_x(0);
  b->set_pixel_y(0);
  SSL_DetectionRobot* r = d->add_robots_blue();
  r->set_confidence(1.0f);
  r->set_robot_id(4);
  r->set_x(-2000.0f);
  r->set_y(1000.0f);
  r->set_orientation(1.5f);
  r->set_pixel_x(0);
  r->set_pixel_y(0);
  auto* geometry = w.mutable_geometry();
  auto* c = geometry->add_calib();
  c->set_camera_id(3);
  for (auto set : {&SSL_GeometryCameraCalibration::set_focal_length, &SSL_GeometryCameraCalibration::set_principal_point_x,
                   &SSL_GeometryCameraCalibration::set_principal_point_y, &SSL_GeometryCameraCalibration::set_distortion,
                   &SSL_GeometryCameraCalibration::set_q0, &SSL_GeometryCameraCalibration::set_q1,
                   &SSL_GeometryCameraCalibration::set_q2, &SSL_GeometryCameraCalibration::set_q3,
                   &SSL_GeometryCameraCalibration::set_tx, &SSL_GeometryCameraCalibration::set_ty,
                   &SSL_GeometryCameraCalibration::set_tz})
    (c->*set)(0.0f);
  c->set_derived_camera_world_tx(-3000.0f);
  c->set_derived_camera_world_ty(2250.0f);
  c->set_derived_camera_world_tz(4000.0f);
}

template <typename Wrapper>
void expect_decoded(std::int32_t log_type) {
  Wrapper w;
  fill(w);
  auto* f = w.mutable_geometry()->mutable_field();
  f->set_field_length(12000);
  f->set_field_width(9000);
  f->set_boundary_width(300);
  if constexpr (std::is_same_v<Wrapper, SSL_WrapperPacket>) {
    f->set_goal_width(1800);
    f->set_goal_depth(180);
  } else {
    for (auto set : {&RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_line_width,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_referee_width,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_goal_width,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_goal_depth,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_goal_wall_width,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_center_circle_radius,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_defense_radius,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_defense_stretch,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_free_kick_from_defense_dist,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_penalty_spot_from_field_line_dist,
                     &RoboCup2014Legacy::Geometry::SSL_GeometryFieldSize::set_penalty_line_from_spot_dist})
      (f->*set)(100);
  }
  VisionDecoder decoder;
  ASSERT_TRUE(decoder.decode(log_type, w.SerializeAsString(), 2'000'000'000));
  ASSERT_TRUE(decoder.has_frame());
  ASSERT_TRUE(decoder.has_geometry());
  const CameraFrame& frame = decoder.frame();
  EXPECT_EQ(frame.camera_id, 3);
  EXPECT_EQ(frame.frame_number, 7u);
  EXPECT_DOUBLE_EQ(frame.t_capture_s, 12.5);
  EXPECT_DOUBLE_EQ(frame.t_receive_s, 2.0);
  ASSERT_EQ(frame.balls.size(), 1u);
  EXPECT_NEAR(frame.balls[0].p_F_m.x(), 1.5, 1e-9);
  EXPECT_NEAR(frame.balls[0].p_F_m.y(), -0.25, 1e-9);
  ASSERT_EQ(frame.robots.size(), 1u);
  EXPECT_EQ(frame.robots[0].team, Team::kBlue);
  EXPECT_EQ(frame.robots[0].id, 4);
  EXPECT_NEAR(frame.robots[0].orientation_rad, 1.5, 1e-6);
  const FieldGeometry& g = decoder.geometry();
  EXPECT_DOUBLE_EQ(g.field_length_m, 12.0);
  ASSERT_EQ(g.cameras.size(), 1u);
  ASSERT_TRUE(g.cameras[0].p_FC_m.has_value());
  EXPECT_NEAR((*g.cameras[0].p_FC_m - Eigen::Vector3d(-3.0, 2.25, 4.0)).norm(), 0.0, 1e-9);
}

TEST(VisionDecoder, DecodesTodaysWrapperIntoSiUnits) { expect_decoded<SSL_WrapperPacket>(4); }

TEST(VisionDecoder, DecodesTheLegacy2010WrapperTheSameWay) {
  expect_decoded<RoboCup2014Legacy::Geometry::SSL_WrapperPacket>(2);
}

TEST(VisionDecoder, CountsWhatDoesNotParse) {
  VisionDecoder decoder;
  EXPECT_FALSE(decoder.decode(4, "\xff\xff\xff garbage", 0));
  EXPECT_FALSE(decoder.has_frame());
  EXPECT_EQ(decoder.counters().undecodable, 1u);
  EXPECT_EQ(decoder.counters().packets, 1u);
}

}  // namespace
}  // namespace vigil
