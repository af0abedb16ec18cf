#pragma once
// A calibrated pinhole camera with OpenCV's five-parameter lens distortion
// (k1 k2 p1 p2 k3), posed in the world by x_cam = R * x_world + t.
// Pure maths: no I/O, no OpenCV (sources/images/rig_file reads the files).

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

namespace vigil {

// A ray in the world: origin (the camera centre) and unit direction.
struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;
};

struct PinholeCamera {
  std::string name;
  int width_px = 0;
  int height_px = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::array<double, 5> D{};  // k1 k2 p1 p2 k3, as OpenCV orders them
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();  // metres

  // The camera centre in world coordinates: -R^T t.
  Eigen::Vector3d centre_world() const;
  // World point in the camera frame.
  Eigen::Vector3d to_camera(const Eigen::Vector3d& p_world) const { return R * p_world + t; }

  // Pixel of a world point (distortion applied), or nothing when the point is
  // not in front of the camera. The pixel may lie outside the image: the
  // attention logic needs to know where an out-of-frame ball would be.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_world) const;
  // d(pixel)/d(p_world) at a point in front of the camera (distortion included).
  Eigen::Matrix<double, 2, 3> projection_jacobian(const Eigen::Vector3d& p_world) const;

  // Distorted normalised image coordinates -> pixel, and the inverse
  // (iterative undistortion, exact to 1e-12 within the calibrated image).
  Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const;
  Eigen::Vector2d undistort(const Eigen::Vector2d& pixel) const;
  // The world ray through a pixel.
  Ray back_project(const Eigen::Vector2d& pixel) const;

  bool in_image(const Eigen::Vector2d& pixel, double margin_px = 0.0) const {
    return pixel.x() >= -0.5 + margin_px && pixel.y() >= -0.5 + margin_px &&
           pixel.x() <= width_px - 0.5 - margin_px && pixel.y() <= height_px - 0.5 - margin_px;
  }
  // Focal length in pixels (mean of fx, fy): pixels per metre at 1 m depth.
  double focal_px() const { return 0.5 * (K(0, 0) + K(1, 1)); }
};

}  // namespace vigil
