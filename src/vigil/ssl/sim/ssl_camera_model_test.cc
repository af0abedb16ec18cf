// The simulator's cameras must project exactly as the calibrations they
// publish say; otherwise a tracker tested on them is tested against a world
// that its geometry packets do not describe.
#include "vigil/ssl/sim/ssl_camera_model.h"

#include "vigil/core/units.h"
#include "vigil/ssl/sim/ssl_scenario.h"
#include "vigil/ssl/sources/vision/vision_convert.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

namespace vigil::sim {
namespace {

// The Division B / grSim layout (2 x 2) and the Division A one (4 x 2).
std::vector<std::vector<RigCamera>> rigs() {
  return {scenario_cameras(scenario("passes", 1, 1.0)), scenario_cameras(scenario("match", 1, 1.0))};
}

constexpr double kHeights_m[] = {0.0, 0.0215, 0.15, 0.5, 2.0};

TEST(SslCameraModel, EveryPixelBackProjectedAndProjectedAgainReturnsToItself) {
  std::size_t checked = 0;
  for (const auto& rig : rigs()) {
    for (const RigCamera& c : rig) {
      const SslCameraModel m(c.parameters);
      const int w = c.parameters.image_width_px, h = c.parameters.image_height_px;
      for (double u = -0.5; u <= w - 0.5; u += (w - 1.0) / 24.0) {
        for (double v = -0.5; v <= h - 0.5; v += (h - 1.0) / 24.0) {
          const Eigen::Vector2d pixel(u, v);
          for (double z : kHeights_m) {
            const auto p = m.back_project(pixel, z);
            ASSERT_TRUE(p) << "camera " << c.camera_id << " pixel " << pixel.transpose() << " z " << z;
            EXPECT_EQ(p->z(), z);
            const auto again = m.project(*p);
            ASSERT_TRUE(again);
            EXPECT_LT((*again - pixel).norm(), 1e-9) << "camera " << c.camera_id << " pixel " << pixel.transpose();
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 10000u);
}

TEST(SslCameraModel, FieldPointsProjectedAndBackProjectedReturnToThemselves) {
  std::size_t checked = 0;
  for (const auto& rig : rigs()) {
    for (const RigCamera& c : rig) {
      const SslCameraModel m(c.parameters);
      for (double x = c.cell_min_m.x(); x <= c.cell_max_m.x(); x += 0.1) {
        for (double y = c.cell_min_m.y(); y <= c.cell_max_m.y(); y += 0.1) {
          for (double z : kHeights_m) {
            const Eigen::Vector3d p(x, y, z);
            const auto pixel = m.project(p);
            ASSERT_TRUE(pixel);
            const auto back = m.back_project(*pixel, z);
            ASSERT_TRUE(back);
            EXPECT_LT((*back - p).norm(), 1e-12) << "camera " << c.camera_id << " at " << p.transpose();  // 1e-9 mm
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 50000u);
}

TEST(SslCameraModel, ProjectsWithTheSpecsFormula) {
  // ssl-wire.md 1.5, by hand: a camera 4 m above the origin looking straight
  // down (rotation by pi about x: q = (1, 0, 0, 0), q3 the scalar), so
  // t = -R * centre = (0, 0, 4).
  SslCameraParameters p;
  p.focal_length_px = 500.0;
  p.principal_point_px << 390.0, 290.0;
  p.distortion = 0.2;
  p.q << 1.0, 0.0, 0.0, 0.0;
  p.t_m << 0.0, 0.0, 4.0;
  const SslCameraModel m(p);
  EXPECT_LT((m.centre_F_m() - Eigen::Vector3d(0, 0, 4)).norm(), 1e-15);
  const Eigen::Vector3d point(2.0, 1.0, 0.0);  // p_C = (2, -1, 4), p_u = (0.5, -0.25)
  const Eigen::Vector2d pixel = *m.project(point);
  const Eigen::Vector2d p_d = (pixel - p.principal_point_px) / p.focal_length_px;
  const double r_d = p_d.norm();
  // p_d points along p_u, with r_u = r_d (1 + distortion r_d^2).
  EXPECT_NEAR(p_d.x() / p_d.y(), -2.0, 1e-12);
  EXPECT_NEAR(r_d * (1.0 + 0.2 * r_d * r_d), std::hypot(0.5, 0.25), 1e-15);
  EXPECT_LT(r_d, std::hypot(0.5, 0.25)) << "a positive coefficient pulls points towards the centre (barrel)";
  // A negative coefficient defines pixels only up to where r_u(r_d) turns.
  SslCameraParameters pin = p;
  pin.distortion = -0.1;
  const SslCameraModel n(pin);
  const double r_turn = 1.0 / std::sqrt(0.3);
  EXPECT_TRUE(n.distorted_radius(0.99 * n.undistorted_radius(r_turn)));
  EXPECT_FALSE(n.distorted_radius(1.01 * n.undistorted_radius(r_turn)));
  for (double r_u : {0.0, 0.1, 0.5, 1.0, 1.5}) {
    EXPECT_NEAR(m.undistorted_radius(*m.distorted_radius(r_u)), r_u, 1e-15);
    EXPECT_NEAR(n.undistorted_radius(*n.distorted_radius(0.7 * r_u)), 0.7 * r_u, 1e-15);
  }
}

TEST(SslCameraRig, EachCameraSeesItsCellWithTheOverlapUpToRobotHeight) {
  for (const auto& rig : rigs()) {
    for (const RigCamera& c : rig) {
      const SslCameraModel m(c.parameters);
      const Eigen::Vector2d lo = c.cell_min_m - Eigen::Vector2d::Constant(0.2);
      const Eigen::Vector2d hi = c.cell_max_m + Eigen::Vector2d::Constant(0.2);
      for (double s = 0.0; s <= 1.0; s += 0.01) {
        for (double z : {0.0, 0.0215, 0.15}) {
          for (const Eigen::Vector3d& p : {Eigen::Vector3d(lo.x() + s * (hi.x() - lo.x()), lo.y(), z),
                                           Eigen::Vector3d(lo.x() + s * (hi.x() - lo.x()), hi.y(), z),
                                           Eigen::Vector3d(lo.x(), lo.y() + s * (hi.y() - lo.y()), z),
                                           Eigen::Vector3d(hi.x(), lo.y() + s * (hi.y() - lo.y()), z)}) {
            const auto pixel = m.project(p);
            ASSERT_TRUE(pixel);
            EXPECT_TRUE(m.in_image(*pixel)) << "camera " << c.camera_id << " misses " << p.transpose();
          }
        }
      }
      // Hung about 4 m up, looking down, tilted a little as real mounts are.
      EXPECT_NEAR(m.centre_F_m().z(), 4.0, 0.05);
      const double tilt = std::acos(-m.R_CF().row(2).z());
      EXPECT_GT(tilt, 0.005);
      EXPECT_LT(tilt, 0.1);
    }
  }
}

TEST(SslCameraRig, PublishedCalibrationsAreExactlyTheCamerasAndTheirCentresAreDerivedCameraWorld) {
  for (const char* name : {"passes", "match"}) {
    ScenarioOptions o = scenario(name, 1, 0.1);
    const SimOutput s = run_scenario(o);
    SSL_GeometryData wire;
    ssl::to_geometry_data(s.geometry, wire);
    const std::vector<RigCamera> rig = scenario_cameras(o);
    ASSERT_EQ(wire.calib_size(), static_cast<int>(rig.size()));
    for (const SSL_GeometryCameraCalibration& c : wire.calib()) {
      // The camera centre from the pose, in mm as on the wire: -R(q)^T t.
      const Eigen::Quaterniond q(c.q3(), c.q0(), c.q1(), c.q2());
      const Eigen::Vector3d t_mm(c.tx(), c.ty(), c.tz());
      const Eigen::Vector3d centre_mm = -(q.normalized().toRotationMatrix().transpose() * t_mm);
      const Eigen::Vector3d derived_mm(c.derived_camera_world_tx(), c.derived_camera_world_ty(),
                                       c.derived_camera_world_tz());
      EXPECT_LT((centre_mm - derived_mm).norm(), 1e-3) << name << " camera " << c.camera_id();
      EXPECT_GT(c.focal_length(), 100.0f);
      EXPECT_NE(c.distortion(), 0.0f);
    }
    // Decoded, the calibration is the very one that made the detections.
    const FieldGeometry decoded = ssl::to_field_geometry(wire);
    ASSERT_EQ(decoded.cameras.size(), rig.size());
    for (std::size_t i = 0; i < rig.size(); ++i) {
      ASSERT_TRUE(decoded.cameras[i].model);
      const SslCameraParameters& a = *decoded.cameras[i].model;
      const SslCameraParameters& b = rig[i].parameters;
      EXPECT_EQ(decoded.cameras[i].camera_id, rig[i].camera_id);
      EXPECT_EQ(a.focal_length_px, b.focal_length_px);
      EXPECT_EQ(a.principal_point_px, b.principal_point_px);
      EXPECT_EQ(a.distortion, b.distortion);
      EXPECT_EQ(a.q, b.q);
      EXPECT_EQ(a.t_m, b.t_m);
      EXPECT_EQ(a.image_width_px, b.image_width_px);
      EXPECT_EQ(a.image_height_px, b.image_height_px);
    }
  }
}

}  // namespace
}  // namespace vigil::sim
