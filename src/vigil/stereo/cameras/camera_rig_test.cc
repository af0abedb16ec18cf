#include "vigil/stereo/cameras/camera_rig.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <vector>

namespace vigil {
namespace {

// A camera at `centre_m` looking at `target_m`, image x to the right and y
// down, world z up (so the camera's y axis points as far down as it can).
PinholeCamera look_at(const std::string& name, const Eigen::Vector3d& centre_m, const Eigen::Vector3d& target_m,
                      double k1 = -0.2) {
  PinholeCamera cam;
  cam.name = name;
  cam.width_px = 1280;
  cam.height_px = 1024;
  cam.K << 1000.0, 0.0, 640.0, 0.0, 1000.0, 512.0, 0.0, 0.0, 1.0;
  cam.D = {k1, 0.05, 2e-4, -3e-4, 0.0};
  const Eigen::Vector3d z = (target_m - centre_m).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  cam.R.row(0) = x.transpose();
  cam.R.row(1) = y.transpose();
  cam.R.row(2) = z.transpose();
  cam.t = -cam.R * centre_m;
  return cam;
}

// Four cameras around a 2 m volume centred 1 m above the floor, at ranges
// of 3 to 5 m so that the cameras' information differs.
CameraRig four_cameras() {
  const Eigen::Vector3d target(0.0, 0.0, 1.0);
  return CameraRig({look_at("a", {3.0, 0.0, 1.5}, target), look_at("b", {0.0, 3.5, 2.0}, target, -0.1),
                    look_at("c", {-4.0, 0.5, 1.2}, target, -0.3), look_at("d", {0.3, -5.0, 2.5}, target, 0.0)});
}

Eigen::Vector3d random_point(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  return {u(rng), u(rng), 1.0 + u(rng)};
}

std::vector<PixelObservation> observe(const CameraRig& rig, const Eigen::Vector3d& p, const std::vector<int>& cams,
                                      const std::vector<double>& sigma_px) {
  std::vector<PixelObservation> obs;
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const auto px = rig.camera(cams[i]).project(p);
    EXPECT_TRUE(px.has_value());
    obs.push_back({cams[i], *px, sigma_px[i]});
  }
  return obs;
}

TEST(RigTriangulation, IndexOfAndProject) {
  const CameraRig rig = four_cameras();
  EXPECT_EQ(rig.size(), 4);
  EXPECT_EQ(rig.index_of("c"), 2);
  EXPECT_EQ(rig.index_of("e"), -1);
  const Eigen::Vector3d p(0.1, 0.2, 1.1);
  const auto px = rig.project(p);
  ASSERT_EQ(px.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(px[i].has_value());
    EXPECT_EQ(*px[i], *rig.camera(i).project(p));
    EXPECT_TRUE(rig.camera(i).in_image(*px[i]));
  }
  // Behind camera a (it sits at x = 3 looking towards -x).
  const auto behind = rig.project({4.0, 0.0, 1.5});
  EXPECT_FALSE(behind[0].has_value());
  EXPECT_TRUE(behind[2].has_value());
}

TEST(RigTriangulation, ExactWithoutNoiseForTwoThreeAndFourCameras) {
  const CameraRig rig = four_cameras();
  std::mt19937 rng(1);
  const std::vector<std::vector<int>> subsets{{0, 1}, {2, 3}, {0, 2}, {1, 2, 3}, {0, 1, 2, 3}};
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d p = random_point(rng);
    for (const auto& cams : subsets) {
      const auto obs = observe(rig, p, cams, std::vector<double>(cams.size(), 0.5));
      const auto t = rig.triangulate(obs);
      ASSERT_TRUE(t.has_value()) << "trial " << trial << ", " << cams.size() << " cameras";
      EXPECT_LT((t->position_m - p).norm(), 1e-9) << "trial " << trial << ", " << cams.size() << " cameras";
      EXPECT_LT(t->rms_reprojection_px, 1e-7);
      EXPECT_EQ(t->cameras, static_cast<int>(cams.size()));
    }
  }
}

// Normalised estimation error squared e^T P^-1 e over seeded trials: its
// mean is 3 (the dimension) when the covariance is consistent, and its
// standard error over N trials is sqrt(2 * 3 / N), 0.055 for N = 2000.
struct Consistency {
  double mean_nees = 0.0;
  double fraction_in_95 = 0.0;  // chi-squared(3) 95 % bound, 7.815
  double mean_rms_px = 0.0;
};
Consistency run_nees(const CameraRig& rig, const std::vector<int>& cams, const std::vector<double>& sigma_px,
                     unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  constexpr int kTrials = 2000;
  Consistency c;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::Vector3d p = random_point(rng);
    auto obs = observe(rig, p, cams, sigma_px);
    for (auto& o : obs) o.pixel += o.sigma_px * Eigen::Vector2d(noise(rng), noise(rng));
    const auto t = rig.triangulate(obs);
    EXPECT_TRUE(t.has_value());
    if (!t) continue;
    const Eigen::Vector3d e = t->position_m - p;
    const double nees = e.dot(t->covariance_m2.ldlt().solve(e));
    c.mean_nees += nees / kTrials;
    c.fraction_in_95 += (nees < 7.815) / static_cast<double>(kTrials);
    c.mean_rms_px += t->rms_reprojection_px / kTrials;
    // The reported rms is that of the reported point, recomputed here.
    double sum_sq = 0.0;
    for (const auto& o : obs) sum_sq += (*rig.camera(o.camera).project(t->position_m) - o.pixel).squaredNorm();
    EXPECT_NEAR(t->rms_reprojection_px, std::sqrt(sum_sq / obs.size()), 1e-9);
  }
  return c;
}

TEST(RigTriangulation, CovarianceIsConsistentWithNoiseOnTwoCameras) {
  const Consistency c = run_nees(four_cameras(), {0, 1}, {0.5, 0.5}, 42);
  EXPECT_NEAR(c.mean_nees, 3.0, 0.2);
  EXPECT_NEAR(c.fraction_in_95, 0.95, 0.015);
  // Two cameras leave 4 - 3 = 1 degree of freedom in the residual.
  EXPECT_GT(c.mean_rms_px, 0.1);
}

TEST(RigTriangulation, CovarianceIsConsistentWithUnequalNoiseOnFourCameras) {
  // The nearest camera, a, is ten times noisier than the others. The linear
  // ray-distance solution alone weights it by angle, not by range, and
  // scores a mean NEES of about 3.35 here; the Gauss-Newton step brings it
  // to 3.
  const Consistency c = run_nees(four_cameras(), {0, 1, 2, 3}, {3.0, 0.3, 0.3, 0.3}, 7);
  EXPECT_NEAR(c.mean_nees, 3.0, 0.2);
  EXPECT_NEAR(c.fraction_in_95, 0.95, 0.015);
}

TEST(RigTriangulation, CovarianceShrinksWithMoreCameras) {
  const CameraRig rig = four_cameras();
  const Eigen::Vector3d p(0.2, -0.1, 1.3);
  const auto two = rig.triangulate(observe(rig, p, {0, 1}, {0.5, 0.5}));
  const auto four = rig.triangulate(observe(rig, p, {0, 1, 2, 3}, {0.5, 0.5, 0.5, 0.5}));
  ASSERT_TRUE(two && four);
  // Adding information can only shrink the covariance: P2 - P4 is PSD.
  const Eigen::Matrix3d diff = two->covariance_m2 - four->covariance_m2;
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(diff).eigenvalues().minCoeff(), -1e-15);
  EXPECT_LT(four->covariance_m2.trace(), 0.7 * two->covariance_m2.trace());
  // Symmetric, positive definite, and of the size the geometry implies: a
  // 0.5 px centroid at 3 m with f = 1000 px is 1.5 mm across the ray.
  EXPECT_EQ(two->covariance_m2, two->covariance_m2.transpose());
  const double sigma_max_m = std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(two->covariance_m2).eigenvalues().maxCoeff());
  EXPECT_GT(sigma_max_m, 1e-3);
  EXPECT_LT(sigma_max_m, 5e-3);
}

TEST(RigTriangulation, RejectsOneCamera) {
  const CameraRig rig = four_cameras();
  const Eigen::Vector3d p(0.0, 0.0, 1.0);
  EXPECT_FALSE(rig.triangulate(observe(rig, p, {1}, {0.5})).has_value());
  EXPECT_FALSE(rig.triangulate({}).has_value());
  // Two sightings by one camera are still one viewpoint.
  auto twice = observe(rig, p, {1, 1}, {0.5, 0.5});
  twice[1].pixel += Eigen::Vector2d(3.0, -2.0);
  EXPECT_FALSE(rig.triangulate(twice).has_value());
}

TEST(RigTriangulation, RejectsNearlyParallelRays) {
  // Two cameras 0.1 mm apart watching a point 5 m away: 2e-5 rad between rays.
  const Eigen::Vector3d target(0.0, 5.0, 1.0);
  const CameraRig close({look_at("l", {0.0, 0.0, 1.0}, target), look_at("r", {1e-4, 0.0, 1.0}, target)});
  const auto obs = observe(close, target + Eigen::Vector3d(0.1, 0.0, 0.05), {0, 1}, {0.5, 0.5});
  EXPECT_FALSE(close.triangulate(obs).has_value());
  // One camera straight behind the other on the line of sight: identical rays.
  const CameraRig inline_rig({look_at("front", {0.0, 0.0, 1.0}, target), look_at("back", {0.0, -2.0, 1.0}, target)});
  EXPECT_FALSE(inline_rig.triangulate(observe(inline_rig, target, {0, 1}, {0.5, 0.5})).has_value());
  // The same pair with a 0.5 m baseline triangulates.
  const CameraRig wide({look_at("l", {0.0, 0.0, 1.0}, target), look_at("r", {0.5, 0.0, 1.0}, target)});
  EXPECT_TRUE(wide.triangulate(observe(wide, target, {0, 1}, {0.5, 0.5})).has_value());
}

TEST(RigTriangulation, RejectsRaysThatMeetBehindTheCameras) {
  // Two cameras side by side looking along +y; camera l sees something to
  // its left and r to its right, so the lines cross behind both cameras.
  const Eigen::Vector3d ahead(0.0, 10.0, 1.0);
  const CameraRig rig({look_at("l", {-0.5, 0.0, 1.0}, ahead + Eigen::Vector3d(-0.5, 0, 0)),
                       look_at("r", {0.5, 0.0, 1.0}, ahead + Eigen::Vector3d(0.5, 0, 0))});
  const std::vector<PixelObservation> obs{{0, {400.0, 512.0}, 0.5}, {1, {880.0, 512.0}, 0.5}};
  EXPECT_FALSE(rig.triangulate(obs).has_value());
  // Mirrored pixels converge in front and are accepted.
  const std::vector<PixelObservation> ok{{0, {880.0, 512.0}, 0.5}, {1, {400.0, 512.0}, 0.5}};
  const auto t = rig.triangulate(ok);
  ASSERT_TRUE(t.has_value());
  EXPECT_GT(t->position_m.y(), 0.5);
}

TEST(RigTriangulation, RejectsInvalidObservations) {
  const CameraRig rig = four_cameras();
  const Eigen::Vector3d p(0.0, 0.0, 1.0);
  auto obs = observe(rig, p, {0, 1}, {0.5, 0.5});
  ASSERT_TRUE(rig.triangulate(obs).has_value());
  auto bad = obs;
  bad[1].camera = 4;
  EXPECT_FALSE(rig.triangulate(bad).has_value());
  bad = obs;
  bad[0].sigma_px = 0.0;
  EXPECT_FALSE(rig.triangulate(bad).has_value());
  bad = obs;
  bad[0].pixel.x() = std::nan("");
  EXPECT_FALSE(rig.triangulate(bad).has_value());
}

}  // namespace
}  // namespace vigil
