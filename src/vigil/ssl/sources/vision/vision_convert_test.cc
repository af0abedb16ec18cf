// The field's markings travel from SSL-Vision's geometry into FieldGeometry
// (for the live view) and back; markings that are not finite are left out.
#include "vigil/ssl/sources/vision/vision_convert.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vigil::ssl {
namespace {

TEST(VisionConvert, FieldMarkingsRoundTripAndBadOnesAreLeftOut) {
  FieldGeometry g;
  g.penalty_area_depth_m = 1.0;
  g.penalty_area_width_m = 2.0;
  g.center_circle_radius_m = 0.5;
  g.lines.push_back({Eigen::Vector2d(-4.5, -3.0), Eigen::Vector2d(4.5, -3.0), 0.01});
  g.arcs.push_back({Eigen::Vector2d(0, 0), 0.5, 0.0, 2 * M_PI, 0.01});
  SSL_GeometryData data;
  to_geometry_data(g, data);
  // A hostile or broken line: NaN coordinates.
  SSL_FieldLineSegment* bad = data.mutable_field()->add_field_lines();
  bad->set_name("bad");
  bad->mutable_p1()->set_x(std::nanf(""));
  bad->mutable_p1()->set_y(0);
  bad->mutable_p2()->set_x(0);
  bad->mutable_p2()->set_y(0);
  bad->set_thickness(10);

  const FieldGeometry back = to_field_geometry(data);
  EXPECT_DOUBLE_EQ(back.penalty_area_depth_m, 1.0);
  EXPECT_DOUBLE_EQ(back.penalty_area_width_m, 2.0);
  EXPECT_DOUBLE_EQ(back.center_circle_radius_m, 0.5);
  ASSERT_EQ(back.lines.size(), 1u) << "the NaN line is left out";
  EXPECT_NEAR(back.lines[0].p2_m.x(), 4.5, 1e-6);
  EXPECT_NEAR(back.lines[0].thickness_m, 0.01, 1e-6);
  ASSERT_EQ(back.arcs.size(), 1u);
  EXPECT_NEAR(back.arcs[0].radius_m, 0.5, 1e-6);
  EXPECT_NEAR(back.arcs[0].a2_rad, 2 * M_PI, 1e-6);

  // No more than 64 of each are kept, whatever a packet holds.
  for (int i = 0; i < 1000; ++i) *data.mutable_field()->add_field_lines() = data.field().field_lines(0);
  EXPECT_EQ(to_field_geometry(data).lines.size(), FieldGeometry::kMaxMarkings);
}

}  // namespace
}  // namespace vigil::ssl
