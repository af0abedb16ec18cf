#include "vigil/ssl/filters/ground_projection.h"
#include "vigil/ssl/testing/vision_scene.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <vector>

namespace vigil {
namespace {

using testing::kBallRadius_m;

struct Case {
  Eigen::Vector3d p;
  Eigen::Vector3d c;
  double plane_z;
};

std::vector<Case> cases() {
  return {
      {{1.0, 0.5, 0.3}, {3.0, 2.25, 4.0}, kBallRadius_m},
      {{-2.0, 1.5, 1.2}, {-3.0, 2.25, 4.0}, kBallRadius_m},
      {{0.0, 0.0, kBallRadius_m}, {3.0, 2.25, 4.0}, kBallRadius_m},
      {{4.5, -3.0, 0.05}, {3.0, -2.25, 3.5}, kBallRadius_m},
      {{3.0, 2.25, 2.0}, {3.0, 2.25, 4.0}, kBallRadius_m},  // straight below the camera
      {{-1.0, -1.0, 0.6}, {0.5, 0.2, 5.0}, 0.0},
      {{2.0, 2.0, 3.0}, {-3.0, 2.25, 4.0}, kBallRadius_m},  // close under the camera's height
  };
}

TEST(GroundProjection, PointOnThePlaneProjectsToItself) {
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(3.0, 2.25, 4.0), Eigen::Vector3d(-3.0, 2.25, 4.0),
                                   Eigen::Vector3d(0.0, 0.0, 3.0)}) {
    for (const Eigen::Vector2d& xy : {Eigen::Vector2d(1.0, 0.5), Eigen::Vector2d(-4.0, -2.9),
                                      Eigen::Vector2d(3.0, 2.25), Eigen::Vector2d(0.0, 0.0)}) {
      const Eigen::Vector3d p(xy.x(), xy.y(), kBallRadius_m);
      const Eigen::Vector2d g = ground_projection(p, c, kBallRadius_m);
      EXPECT_NEAR((g - xy).norm(), 0.0, 1e-12) << "c=" << c.transpose() << " p=" << p.transpose();
    }
  }
  // Another plane height: the point on that plane is its own projection.
  const Eigen::Vector2d g = ground_projection(Eigen::Vector3d(1.0, 2.0, 0.0), Eigen::Vector3d(3, 2.25, 4), 0.0);
  EXPECT_NEAR((g - Eigen::Vector2d(1.0, 2.0)).norm(), 0.0, 1e-12);
}

TEST(GroundProjection, PointAboveThePlaneProjectsFurtherAlongTheRay) {
  for (const Case& k : cases()) {
    if (k.p.z() <= k.plane_z) continue;
    const Eigen::Vector2d g = ground_projection(k.p, k.c, k.plane_z);
    const Eigen::Vector3d g3(g.x(), g.y(), k.plane_z);
    // Collinear with the camera centre and the point.
    const Eigen::Vector3d a = k.p - k.c, b = g3 - k.c;
    EXPECT_LE(a.cross(b).norm(), 1e-12 * a.norm() * b.norm()) << "p=" << k.p.transpose();
    // On the same side of the camera, and beyond the point.
    EXPECT_GT(a.dot(b), 0.0);
    EXPECT_GT(b.norm(), a.norm());
    // Horizontally further from the camera, by the ratio of the depths
    // (unless the point is straight below the camera).
    const double d_point = (k.p.head<2>() - k.c.head<2>()).norm();
    const double d_proj = (g - k.c.head<2>()).norm();
    const double ratio = (k.c.z() - k.plane_z) / (k.c.z() - k.p.z());
    EXPECT_NEAR(d_proj, d_point * ratio, 1e-12 * (1.0 + d_proj));
    if (d_point > 1e-9) {
      EXPECT_GT(d_proj, d_point);
    } else {
      EXPECT_NEAR((g - k.c.head<2>()).norm(), 0.0, 1e-12);
    }
  }
  // A worked number: camera at (0, 0, 4), ball at (1, 0, 2.0215) over the
  // plane z = 0.0215: depth ratio 3.9785 / 1.9785, so x = 2.01087...
  const Eigen::Vector2d g = ground_projection(Eigen::Vector3d(1.0, 0.0, 2.0215), Eigen::Vector3d(0, 0, 4), kBallRadius_m);
  EXPECT_NEAR(g.x(), 3.9785 / 1.9785, 1e-12);
  EXPECT_NEAR(g.y(), 0.0, 1e-15);
}

TEST(GroundProjection, JacobianMatchesCentralFiniteDifferences) {
  for (const Case& k : cases()) {
    const Eigen::Matrix<double, 2, 3> J = ground_projection_jacobian(k.p, k.c, k.plane_z);
    Eigen::Matrix<double, 2, 3> Jn;
    for (int i = 0; i < 3; ++i) {
      const double h = 1e-6 * std::max(1.0, std::abs(k.p(i)));
      Eigen::Vector3d pp = k.p, pm = k.p;
      pp(i) += h;
      pm(i) -= h;
      Jn.col(i) = (ground_projection(pp, k.c, k.plane_z) - ground_projection(pm, k.c, k.plane_z)) / (2.0 * h);
    }
    const double scale = std::max(1.0, J.cwiseAbs().maxCoeff());
    EXPECT_LE((J - Jn).cwiseAbs().maxCoeff(), 1e-6 * scale) << "p=" << k.p.transpose() << "\nJ=\n"
                                                             << J << "\nnumeric=\n"
                                                             << Jn;
    // The height column is not trivially zero away from the nadir: the
    // check above would be weak if it were.
    if ((k.p.head<2>() - k.c.head<2>()).norm() > 0.1) {
      EXPECT_GT(J.col(2).norm(), 0.01);
    }
  }
}

}  // namespace
}  // namespace vigil
