#include "vigil/stereo/cameras/pinhole_camera.h"

#include <Eigen/Dense>
#include <cmath>

namespace vigil {
namespace {

// Points closer than this to the camera plane are "behind" it: their pixel
// is meaningless and its Jacobian explodes.
constexpr double kMinDepthM = 1e-6;

}  // namespace

Eigen::Vector3d PinholeCamera::centre_world() const { return -R.transpose() * t; }

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& n) const {
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (D[0] + r2 * (D[1] + r2 * D[4]));
  const double xd = x * radial + 2.0 * D[2] * x * y + D[3] * (r2 + 2.0 * x * x);
  const double yd = y * radial + D[2] * (r2 + 2.0 * y * y) + 2.0 * D[3] * x * y;
  return {K(0, 0) * xd + K(0, 1) * yd + K(0, 2), K(1, 1) * yd + K(1, 2)};
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& p_world) const {
  const Eigen::Vector3d c = to_camera(p_world);
  if (c.z() < kMinDepthM) return std::nullopt;
  return distort({c.x() / c.z(), c.y() / c.z()});
}

Eigen::Matrix<double, 2, 3> PinholeCamera::projection_jacobian(const Eigen::Vector3d& p_world) const {
  const Eigen::Vector3d c = to_camera(p_world);
  const double z = std::max(c.z(), kMinDepthM);
  const double x = c.x() / z, y = c.y() / z;
  // d(normalised)/d(camera point)
  Eigen::Matrix<double, 2, 3> dn_dc;
  dn_dc << 1.0 / z, 0.0, -x / z, 0.0, 1.0 / z, -y / z;
  // d(distorted normalised)/d(normalised), from the distortion polynomial.
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (D[0] + r2 * (D[1] + r2 * D[4]));
  const double dradial_dr2 = D[0] + r2 * (2.0 * D[1] + 3.0 * r2 * D[4]);
  Eigen::Matrix2d dd_dn;
  dd_dn(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * D[2] * y + 6.0 * D[3] * x;
  dd_dn(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * D[2] * x + 2.0 * D[3] * y;
  dd_dn(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * D[2] * x + 2.0 * D[3] * y;
  dd_dn(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * D[2] * y + 2.0 * D[3] * x;
  const Eigen::Matrix2d k2 = K.topLeftCorner<2, 2>();
  return k2 * dd_dn * dn_dc * R;
}

Eigen::Vector2d PinholeCamera::undistort(const Eigen::Vector2d& pixel) const {
  // Distorted normalised coordinates from the pixel (K is upper triangular).
  const double yd = (pixel.y() - K(1, 2)) / K(1, 1);
  const double xd = (pixel.x() - K(0, 2) - K(0, 1) * yd) / K(0, 0);
  const Eigen::Vector2d target(xd, yd);
  // Newton's method on distort(n) = pixel: converges in a few steps for any
  // lens a calibration would produce, where the fixed-point iteration that
  // OpenCV uses needs many more.
  Eigen::Vector2d n = target;
  const Eigen::Matrix2d k2_inv = K.topLeftCorner<2, 2>().inverse();
  for (int it = 0; it < 20; ++it) {
    const Eigen::Vector2d err = k2_inv * (distort(n) - pixel);
    if (err.squaredNorm() < 1e-26) break;
    // Jacobian of the distorted normalised point w.r.t. n, by the same
    // polynomial as in projection_jacobian.
    const double x = n.x(), y = n.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (D[0] + r2 * (D[1] + r2 * D[4]));
    const double dr = D[0] + r2 * (2.0 * D[1] + 3.0 * r2 * D[4]);
    Eigen::Matrix2d J;
    J << radial + 2.0 * x * x * dr + 2.0 * D[2] * y + 6.0 * D[3] * x,
        2.0 * x * y * dr + 2.0 * D[2] * x + 2.0 * D[3] * y,
        2.0 * x * y * dr + 2.0 * D[2] * x + 2.0 * D[3] * y,
        radial + 2.0 * y * y * dr + 6.0 * D[2] * y + 2.0 * D[3] * x;
    n -= J.inverse() * err;
  }
  return n;
}

Ray PinholeCamera::back_project(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d n = undistort(pixel);
  const Eigen::Vector3d dir_cam(n.x(), n.y(), 1.0);
  return {centre_world(), (R.transpose() * dir_cam).normalized()};
}

}  // namespace vigil
