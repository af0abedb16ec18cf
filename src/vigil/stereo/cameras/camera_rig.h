#pragma once
// Any number of calibrated cameras watching one volume, and the paper's
// pseudo-inverse p+: least-squares triangulation over every camera that sees
// the ball, with the uncertainty of the result.

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "vigil/stereo/cameras/pinhole_camera.h"

namespace vigil {

// One camera's sighting: which camera (index into the rig) and where.
struct PixelObservation {
  int camera = 0;
  Eigen::Vector2d pixel;
  double sigma_px = 0.5;  // 1-sigma of the centroid, per axis
};

struct Triangulation {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Identity();
  double rms_reprojection_px = 0.0;  // how well the rays agree
  int cameras = 0;
};

class CameraRig {
 public:
  CameraRig() = default;
  explicit CameraRig(std::vector<PinholeCamera> cameras) : cameras_(std::move(cameras)) {}

  const std::vector<PinholeCamera>& cameras() const { return cameras_; }
  const PinholeCamera& camera(int i) const { return cameras_[i]; }
  int size() const { return static_cast<int>(cameras_.size()); }
  // Index of the camera with that name, or -1.
  int index_of(std::string_view name) const;

  // The paper's p: every camera's pixel of a world point (nothing for a
  // camera the point is behind).
  std::vector<std::optional<Eigen::Vector2d>> project(const Eigen::Vector3d& p_world) const;

  // The paper's p+: the point closest to all rays (linear least squares),
  // refined by Gauss-Newton on the reprojection error, weighted by each
  // observation's sigma. Needs at least two cameras with non-parallel rays;
  // otherwise nothing. The covariance is (J^T W J)^-1 at the solution.
  // Also nothing when the rays meet behind a camera, or an observation names
  // no camera of the rig or has a non-finite pixel or a sigma <= 0.
  // rms_reprojection_px is the root mean square over the observations of
  // the distance between the observed pixel and the solution's projection.
  std::optional<Triangulation> triangulate(std::span<const PixelObservation> observations) const;

 private:
  std::vector<PinholeCamera> cameras_;
};

}  // namespace vigil
