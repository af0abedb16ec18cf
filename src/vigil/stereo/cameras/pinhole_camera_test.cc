#include "vigil/stereo/cameras/pinhole_camera.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <cmath>
#include <random>
#include <vector>

namespace vigil {
namespace {

// A 1280x1024 camera with a lens as strong as a real wide-angle calibration:
// at the image corners the distortion moves a pixel by more than 100 px.
PinholeCamera realistic_camera() {
  PinholeCamera cam;
  cam.name = "left";
  cam.width_px = 1280;
  cam.height_px = 1024;
  cam.K << 1100.0, 0.0, 641.3, 0.0, 1095.5, 509.8, 0.0, 0.0, 1.0;
  cam.D = {-0.25, 0.1, 1e-3, -5e-4, -0.02};
  cam.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, -1.0, 0.4).normalized()).toRotationMatrix();
  cam.t = Eigen::Vector3d(0.12, -0.4, 2.5);
  return cam;
}

cv::Mat camera_matrix(const PinholeCamera& c) {
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) K.at<double>(r, k) = c.K(r, k);
  return K;
}
cv::Mat distortion(const PinholeCamera& c) { return cv::Mat(1, 5, CV_64F, const_cast<double*>(c.D.data())).clone(); }
cv::Mat rodrigues(const Eigen::Matrix3d& R) {
  cv::Mat Rm(3, 3, CV_64F), rvec;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) Rm.at<double>(r, k) = R(r, k);
  cv::Rodrigues(Rm, rvec);
  return rvec;
}

// Every 16th pixel over the whole image, borders and corners included.
std::vector<Eigen::Vector2d> pixel_grid(const PinholeCamera& c) {
  std::vector<Eigen::Vector2d> px;
  for (int v = 0;; v += 16) {
    const int vv = std::min(v, c.height_px - 1);
    for (int u = 0;; u += 16) {
      const int uu = std::min(u, c.width_px - 1);
      px.emplace_back(uu, vv);
      if (uu == c.width_px - 1) break;
    }
    if (vv == c.height_px - 1) break;
  }
  return px;
}

// OpenCV's undistortion of the grid to normalised coordinates. Its
// fixed-point iteration is slow at the corners of a strong lens, so it is
// given many iterations and a tight pixel tolerance.
std::vector<cv::Point2d> opencv_undistort(const PinholeCamera& c, const std::vector<Eigen::Vector2d>& px) {
  std::vector<cv::Point2d> in, out;
  for (const auto& p : px) in.emplace_back(p.x(), p.y());
  cv::undistortPoints(in, out, camera_matrix(c), distortion(c), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 2000, 1e-13));
  return out;
}

TEST(PinholeCamera, ProjectMatchesOpenCVOverTheWholeImage) {
  const PinholeCamera cam = realistic_camera();
  // World points behind every grid pixel at several depths, placed through
  // OpenCV's own undistortion so that the points cover the image corners.
  const auto px = pixel_grid(cam);
  const auto normalised = opencv_undistort(cam, px);
  std::vector<cv::Point3d> world;
  std::vector<Eigen::Vector3d> world_e;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> depth(0.5, 8.0);
  for (const auto& n : normalised) {
    const double z = depth(rng);
    const Eigen::Vector3d p_cam(n.x * z, n.y * z, z);
    const Eigen::Vector3d p_world = cam.R.transpose() * (p_cam - cam.t);
    world_e.push_back(p_world);
    world.emplace_back(p_world.x(), p_world.y(), p_world.z());
  }
  std::vector<cv::Point2d> cv_px;
  const cv::Mat tvec = (cv::Mat_<double>(3, 1) << cam.t.x(), cam.t.y(), cam.t.z());
  cv::projectPoints(world, rodrigues(cam.R), tvec, camera_matrix(cam), distortion(cam), cv_px);
  int corners = 0;
  for (std::size_t i = 0; i < world.size(); ++i) {
    const auto p = cam.project(world_e[i]);
    ASSERT_TRUE(p.has_value()) << "point " << i;
    EXPECT_NEAR(p->x(), cv_px[i].x, 1e-8) << "grid pixel " << px[i].transpose();
    EXPECT_NEAR(p->y(), cv_px[i].y, 1e-8) << "grid pixel " << px[i].transpose();
    // OpenCV's undistortion, our distortion: the grid pixel comes back.
    EXPECT_NEAR(p->x(), px[i].x(), 1e-6);
    EXPECT_NEAR(p->y(), px[i].y(), 1e-6);
    corners += (px[i] - Eigen::Vector2d(0, 0)).norm() < 1.0 || (px[i] - Eigen::Vector2d(1279, 1023)).norm() < 1.0;
  }
  EXPECT_EQ(corners, 2) << "the grid must reach the image corners";
}

TEST(PinholeCamera, UndistortMatchesOpenCVOverTheWholeImage) {
  const PinholeCamera cam = realistic_camera();
  const auto px = pixel_grid(cam);
  const auto cv_n = opencv_undistort(cam, px);
  double max_shift_px = 0.0;
  for (std::size_t i = 0; i < px.size(); ++i) {
    const Eigen::Vector2d n = cam.undistort(px[i]);
    // 1e-9 in normalised coordinates is about 1e-6 px.
    EXPECT_NEAR(n.x(), cv_n[i].x, 1e-9) << "pixel " << px[i].transpose();
    EXPECT_NEAR(n.y(), cv_n[i].y, 1e-9) << "pixel " << px[i].transpose();
    // And exactly the inverse of distort, independent of OpenCV.
    const Eigen::Vector2d back = cam.distort(n);
    EXPECT_NEAR(back.x(), px[i].x(), 1e-9);
    EXPECT_NEAR(back.y(), px[i].y(), 1e-9);
    const Eigen::Vector2d pinhole(cam.K(0, 0) * n.x() + cam.K(0, 2), cam.K(1, 1) * n.y() + cam.K(1, 2));
    max_shift_px = std::max(max_shift_px, (pinhole - px[i]).norm());
  }
  // The lens is strong enough that a wrong undistortion could not pass.
  EXPECT_GT(max_shift_px, 100.0);
}

TEST(PinholeCamera, BackProjectIsTheRayOpenCVUndistorts) {
  const PinholeCamera cam = realistic_camera();
  const auto px = pixel_grid(cam);
  const auto cv_n = opencv_undistort(cam, px);
  const Eigen::Vector3d centre = cam.centre_world();
  // The centre is where the camera frame's origin lands: R c + t = 0.
  EXPECT_LT((cam.R * centre + cam.t).norm(), 1e-12);
  for (std::size_t i = 0; i < px.size(); ++i) {
    const Ray ray = cam.back_project(px[i]);
    EXPECT_LT((ray.origin - centre).norm(), 1e-12);
    EXPECT_NEAR(ray.direction.norm(), 1.0, 1e-12);
    const Eigen::Vector3d want = (cam.R.transpose() * Eigen::Vector3d(cv_n[i].x, cv_n[i].y, 1.0)).normalized();
    EXPECT_LT((ray.direction - want).norm(), 1e-9) << "pixel " << px[i].transpose();
    // Any point on the ray projects back onto the pixel.
    for (double depth_m : {0.3, 2.0, 40.0}) {
      const auto p = cam.project(ray.origin + depth_m * ray.direction);
      ASSERT_TRUE(p.has_value());
      EXPECT_LT((*p - px[i]).norm(), 1e-8) << "pixel " << px[i].transpose() << " at " << depth_m << " m";
    }
  }
}

TEST(PinholeCamera, JacobianMatchesFiniteDifferencesAndOpenCV) {
  const PinholeCamera cam = realistic_camera();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> nx(-0.75, 0.75), ny(-0.6, 0.6), depth(0.5, 6.0);
  const cv::Mat tvec = (cv::Mat_<double>(3, 1) << cam.t.x(), cam.t.y(), cam.t.z());
  const cv::Mat rvec = rodrigues(cam.R);
  for (int trial = 0; trial < 200; ++trial) {
    const double z = depth(rng);
    const Eigen::Vector3d p_cam(nx(rng) * z, ny(rng) * z, z);
    const Eigen::Vector3d p = cam.R.transpose() * (p_cam - cam.t);
    const Eigen::Matrix<double, 2, 3> J = cam.projection_jacobian(p);
    // Central differences: truncation error ~h^2, rounding ~eps/h.
    const double h = 1e-6;
    Eigen::Matrix<double, 2, 3> fd;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d dp = Eigen::Vector3d::Zero();
      dp(k) = h;
      fd.col(k) = (*cam.project(p + dp) - *cam.project(p - dp)) / (2.0 * h);
    }
    const double scale = J.cwiseAbs().maxCoeff();
    EXPECT_LT((J - fd).cwiseAbs().maxCoeff(), 1e-6 * scale) << "trial " << trial << "\nJ=\n" << J << "\nfd=\n" << fd;
    // OpenCV's analytic derivative with respect to the translation is the
    // derivative with respect to the camera-frame point; times R it is ours.
    std::vector<cv::Point3d> one{{p.x(), p.y(), p.z()}};
    std::vector<cv::Point2d> out;
    cv::Mat jac;
    cv::projectPoints(one, rvec, tvec, camera_matrix(cam), distortion(cam), out, jac);
    Eigen::Matrix<double, 2, 3> d_dt;
    for (int r = 0; r < 2; ++r)
      for (int k = 0; k < 3; ++k) d_dt(r, k) = jac.at<double>(r, 3 + k);  // columns: rvec, tvec, f, c, D
    EXPECT_LT((J - d_dt * cam.R).cwiseAbs().maxCoeff(), 1e-9 * scale) << "trial " << trial;
  }
}

TEST(PinholeCamera, PointsBehindTheCameraHaveNoPixel) {
  const PinholeCamera cam = realistic_camera();
  const Ray ray = cam.back_project({300.0, 700.0});
  EXPECT_TRUE(cam.project(ray.origin + 1.0 * ray.direction).has_value());
  EXPECT_FALSE(cam.project(ray.origin - 1.0 * ray.direction).has_value());
  EXPECT_FALSE(cam.project(ray.origin).has_value());
}

TEST(PinholeCamera, InImageUsesPixelCentres) {
  const PinholeCamera cam = realistic_camera();
  EXPECT_TRUE(cam.in_image({-0.5, -0.5}));
  EXPECT_TRUE(cam.in_image({1279.5, 1023.5}));
  EXPECT_FALSE(cam.in_image({-0.6, 10.0}));
  EXPECT_FALSE(cam.in_image({10.0, 1023.6}));
  EXPECT_FALSE(cam.in_image({5.0, 5.0}, 10.0));
  EXPECT_TRUE(cam.in_image({10.0, 10.0}, 10.0));
}

}  // namespace
}  // namespace vigil
