#include "vigil/stereo/cameras/sphere_image.h"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <numbers>

namespace vigil {
namespace {

// Points on the silhouette's boundary for the polygon centroid, evenly
// spaced on the tangent circle. The polygon misses the curved boundary by
// the same amount all round, and the perspective spacing and the lens'
// curvature over a ball's image leave (juggling rig, 35 mm balls) below
// 0.002 px at 24 points against a dense outline.
constexpr int kBoundaryPoints = 24;

}  // namespace

std::optional<Eigen::Vector2d> sphere_image_centroid(const PinholeCamera& camera, const Eigen::Vector3d& centre_world,
                                                     double radius_m) {
  const Eigen::Vector3d c = camera.to_camera(centre_world);
  if (!(radius_m > 0.0)) return camera.project(centre_world);
  const double d = c.norm();
  // Some ray of the cone must not graze the camera plane: the sphere in
  // front with room to spare (a sphere reaching behind the camera has an
  // unbounded image).
  if (!(d > radius_m) || c.z() <= radius_m * 1.0001) return std::nullopt;
  // The tangent cone: axis a = c / d, half-angle asin(r / d). Its rays
  // cos(alpha) a + sin(alpha) (cos(th) e1 + sin(th) e2) meet z = 1 on the
  // silhouette's boundary.
  const Eigen::Vector3d a = c / d;
  const Eigen::Vector3d helper = std::abs(a.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d e1 = a.cross(helper).normalized();
  const Eigen::Vector3d e2 = a.cross(e1);
  const double sa = radius_m / d, ca = std::sqrt(1.0 - sa * sa);
  std::array<Eigen::Vector2d, kBoundaryPoints> q;
  for (int i = 0; i < kBoundaryPoints; ++i) {
    const double th = 2.0 * std::numbers::pi * i / kBoundaryPoints;
    const Eigen::Vector3d ray = ca * a + sa * (std::cos(th) * e1 + std::sin(th) * e2);
    if (ray.z() <= 0.0) return std::nullopt;
    q[i] = camera.distort({ray.x() / ray.z(), ray.y() / ray.z()});
  }
  // Area centroid of the polygon (shoelace), relative to its first vertex
  // for rounding: the coordinates are hundreds of pixels, the polygon tens.
  double area2 = 0.0;
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  for (int i = 0; i < kBoundaryPoints; ++i) {
    const Eigen::Vector2d p0 = q[i] - q[0], p1 = q[(i + 1) % kBoundaryPoints] - q[0];
    const double cross = p0.x() * p1.y() - p1.x() * p0.y();
    area2 += cross;
    moment += cross * (p0 + p1);
  }
  if (!(std::abs(area2) > 0.0)) return camera.project(centre_world);
  return Eigen::Vector2d(q[0] + moment / (3.0 * area2));
}

Eigen::Vector2d sphere_image_offset_px(const PinholeCamera& camera, const Eigen::Vector3d& centre_world,
                                       double radius_m) {
  const auto centroid = sphere_image_centroid(camera, centre_world, radius_m);
  const auto centre = camera.project(centre_world);
  if (!centroid || !centre) return Eigen::Vector2d::Zero();
  return *centroid - *centre;
}

}  // namespace vigil
