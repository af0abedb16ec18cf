#include "vigil/stereo/cameras/sphere_image.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "vigil/stereo/cameras/camera_rig.h"

namespace vigil {
namespace {

// A 1280x1024 camera with the juggling rig's lens (barrel distortion).
PinholeCamera camera_at(const Eigen::Vector3d& centre_world, double yaw_rad) {
  PinholeCamera cam;
  cam.width_px = 1280;
  cam.height_px = 1024;
  cam.K << 1100.0, 0.0, 643.2, 0.0, 1101.2, 508.7, 0.0, 0.0, 1.0;
  cam.D = {-0.118, 0.082, 4e-4, -3e-4, 0.0};
  // Looking along world +y (x_cam = x, y_cam = -z, z_cam = y), turned by yaw.
  Eigen::Matrix3d look;
  look << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  cam.R = look * Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  cam.t = -cam.R * centre_world;
  return cam;
}

// What an ideal centroid of a rendered white sphere measures: the area
// centroid of the pixels whose rays hit it, sampled at step_px over the
// image plane (the ray through each sample undistorted exactly).
Eigen::Vector2d brute_force_centroid(const PinholeCamera& cam, const Eigen::Vector3d& centre_world, double r,
                                     double step_px) {
  const Eigen::Vector3d c = cam.to_camera(centre_world);
  const Eigen::Vector2d p = *cam.project(centre_world);
  const double half = 1.3 * r * cam.focal_px() / c.z() + 2.0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double n = 0.0;
  for (double v = p.y() - half; v <= p.y() + half; v += step_px) {
    for (double u = p.x() - half; u <= p.x() + half; u += step_px) {
      const Eigen::Vector2d xn = cam.undistort({u, v});
      const Eigen::Vector3d d = Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
      const double along = d.dot(c);
      if (along > 0.0 && c.squaredNorm() - along * along <= r * r) {
        sum += Eigen::Vector2d(u, v);
        n += 1.0;
      }
    }
  }
  return sum / n;
}

TEST(SphereImageTest, WithoutDistortionIsTheEllipsesCentre) {
  PinholeCamera cam = camera_at(Eigen::Vector3d(0.0, -2.5, 1.0), 0.0);
  cam.D = {};
  const double r = 0.035;
  const Eigen::Vector3d ball(0.9, 0.2, 1.6);
  const Eigen::Vector3d c = cam.to_camera(ball);
  // The silhouette cone's section with z = 1 is centred at
  // (x, y) z / (z^2 - r^2), outward of the centre's (x, y) / z.
  const Eigen::Vector2d n = c.head<2>() * c.z() / (c.z() * c.z() - r * r);
  const Eigen::Vector2d expected(cam.K(0, 0) * n.x() + cam.K(0, 2), cam.K(1, 1) * n.y() + cam.K(1, 2));
  const auto got = sphere_image_centroid(cam, ball, r);
  ASSERT_TRUE(got);
  // The outline is a polygon of evenly spaced rays: 1e-3 px near a corner.
  EXPECT_NEAR(got->x(), expected.x(), 2e-3);
  EXPECT_NEAR(got->y(), expected.y(), 2e-3);
  // Outward from the principal point.
  const Eigen::Vector2d offset = sphere_image_offset_px(cam, ball, r);
  const Eigen::Vector2d from_pp = *cam.project(ball) - cam.K.block<2, 1>(0, 2);
  EXPECT_GT(offset.dot(from_pp), 0.0);
  EXPECT_GT(offset.norm(), 0.05);
}

TEST(SphereImageTest, MatchesARenderedBallWithDistortion) {
  const PinholeCamera cam = camera_at(Eigen::Vector3d(0.0, -2.5, 1.0), 0.0);
  const double r = 0.035;
  for (const Eigen::Vector3d& ball : {Eigen::Vector3d(0.9, 0.2, 1.6), Eigen::Vector3d(-0.6, -0.5, 0.4),
                                      Eigen::Vector3d(0.05, 0.1, 1.05)}) {
    const Eigen::Vector2d measured = brute_force_centroid(cam, ball, r, 0.05);
    const auto predicted = sphere_image_centroid(cam, ball, r);
    ASSERT_TRUE(predicted);
    // Sampling at 0.05 px leaves about 0.002 px of centroid error.
    EXPECT_NEAR(predicted->x(), measured.x(), 0.006) << ball.transpose();
    EXPECT_NEAR(predicted->y(), measured.y(), 0.006) << ball.transpose();
  }
  EXPECT_FALSE(sphere_image_centroid(cam, cam.centre_world() + Eigen::Vector3d(0.0, 0.02, 0.0), r));
  EXPECT_EQ(sphere_image_offset_px(cam, Eigen::Vector3d(0.3, 0.0, 1.0), 0.0), Eigen::Vector2d::Zero());
}

// The triangulation of two rendered centroids of an off-axis ball is biased
// by the silhouette's shift (outward in both cameras: the ball seems nearer
// and further out); corrected, it finds the centre.
TEST(SphereImageTest, CorrectedCentroidsTriangulateTheCentre) {
  const CameraRig rig({camera_at(Eigen::Vector3d(-0.5, -2.2, 1.0), -0.21), camera_at(Eigen::Vector3d(0.5, -2.2, 1.0), 0.21)});
  const double r = 0.035;
  const Eigen::Vector3d ball(0.75, 0.3, 1.65);
  std::vector<PixelObservation> plain, corrected;
  for (int c = 0; c < rig.size(); ++c) {
    const Eigen::Vector2d measured = brute_force_centroid(rig.camera(c), ball, r, 0.05);
    plain.push_back({c, measured, 0.1});
    corrected.push_back({c, measured - sphere_image_offset_px(rig.camera(c), ball, r), 0.1});
  }
  const auto old_way = rig.triangulate(plain);
  const auto new_way = rig.triangulate(corrected);
  ASSERT_TRUE(old_way && new_way);
  EXPECT_GT((old_way->position_m - ball).norm(), 0.15e-3) << old_way->position_m.transpose();
  EXPECT_LT((new_way->position_m - ball).norm(), 0.05e-3) << new_way->position_m.transpose();
}

}  // namespace
}  // namespace vigil
