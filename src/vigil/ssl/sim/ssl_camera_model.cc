#include "vigil/ssl/sim/ssl_camera_model.h"

#include "vigil/core/units.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace vigil::sim {
namespace {

// What survives the trip through a float field of the geometry packet.
// The float goes through a volatile because GCC 12.2 at -O3 vectorises
// neighbouring double -> float -> double round trips and drops the rounding
// (seen here: t came out unrounded in x and y, rounded in z).
double wire(double x) {
  const volatile float f = static_cast<float>(x);
  return static_cast<double>(f);
}
double wire_mm(double x_m) { return mm_to_m(wire(m_to_mm(x_m))); }

}  // namespace

SslCameraModel::SslCameraModel(const SslCameraParameters& p) : p_(p) {
  // SSL-Vision normalises the quaternion it reads; so must we, since four
  // floats are never exactly of unit length.
  Eigen::Quaterniond q(p.q[3], p.q[0], p.q[1], p.q[2]);
  if (!(q.norm() > 0.0)) throw std::invalid_argument("camera calibration: zero quaternion");
  q.normalize();
  R_CF_ = q.toRotationMatrix();
  centre_F_m_ = -R_CF_.transpose() * p.t_m;
}

std::optional<double> SslCameraModel::distorted_radius(double r_u) const {
  const double k = p_.distortion;
  if (k == 0.0 || r_u == 0.0) return r_u;
  if (k < 0.0) {
    // r_u(r_d) rises only up to r_d = 1/sqrt(-3k); beyond, two image radii
    // would share one ray, so no pixel is defined.
    const double r_d_max = 1.0 / std::sqrt(-3.0 * k);
    if (r_u > undistorted_radius(r_d_max)) return std::nullopt;
  }
  // f(r) = r + k r^3 - r_u is convex for k > 0 and concave for k < 0 on
  // r > 0; starting from r_u, Newton's steps then approach the root from one
  // side only, so the loop ends when a step stops making progress.
  double r = r_u;
  for (int i = 0; i < 100; ++i) {
    const double f = r + k * r * r * r - r_u;
    const double next = r - f / (1.0 + 3.0 * k * r * r);
    const bool progress = k > 0.0 ? next < r : next > r;
    if (!progress) break;
    r = next;
  }
  return r;
}

std::optional<Eigen::Vector2d> SslCameraModel::project(const Eigen::Vector3d& p_F_m) const {
  const Eigen::Vector3d p_C = R_CF_ * p_F_m + p_.t_m;
  if (!(p_C.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d p_u = p_C.head<2>() / p_C.z();
  const double r_u = p_u.norm();
  Eigen::Vector2d p_d = p_u;
  if (r_u > 0.0) {
    const std::optional<double> r_d = distorted_radius(r_u);
    if (!r_d) return std::nullopt;
    p_d *= *r_d / r_u;
  }
  return Eigen::Vector2d(p_.focal_length_px * p_d + p_.principal_point_px);
}

std::optional<Eigen::Vector3d> SslCameraModel::back_project(const Eigen::Vector2d& pixel, double z_F_m) const {
  const Eigen::Vector2d p_d = (pixel - p_.principal_point_px) / p_.focal_length_px;
  const Eigen::Vector2d p_u = p_d * (1.0 + p_.distortion * p_d.squaredNorm());
  const Eigen::Vector3d ray_F = R_CF_.transpose() * Eigen::Vector3d(p_u.x(), p_u.y(), 1.0);
  if (ray_F.z() == 0.0) return std::nullopt;
  const double s = (z_F_m - centre_F_m_.z()) / ray_F.z();
  if (!(s > 0.0)) return std::nullopt;
  Eigen::Vector3d p = centre_F_m_ + s * ray_F;
  p.z() = z_F_m;  // exactly on the plane, not a rounding error off it
  return p;
}

bool SslCameraModel::in_image(const Eigen::Vector2d& pixel) const {
  if (p_.image_width_px <= 0 || p_.image_height_px <= 0) return true;  // size not sent
  return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < p_.image_width_px - 0.5 &&
         pixel.y() < p_.image_height_px - 0.5;
}

SslCameraParameters aim_camera(const Eigen::Vector3d& mount_F_m, const Eigen::Vector3d& look_at_F_m,
                               const Eigen::Vector3d& image_x_F, double focal_length_px, double distortion,
                               int width_px, int height_px) {
  const Eigen::Vector3d z = (look_at_F_m - mount_F_m).normalized();
  const Eigen::Vector3d x = (image_x_F - image_x_F.dot(z) * z).normalized();
  const Eigen::Vector3d y = z.cross(x);  // right-handed, so image y points "down"
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  const Eigen::Quaterniond q(R);
  SslCameraParameters p;
  p.q << wire(q.x()), wire(q.y()), wire(q.z()), wire(q.w());
  // t from the rounded rotation, so that the published pose still puts the
  // camera centre at the mount point (to float precision).
  const Eigen::Quaterniond qw(p.q[3], p.q[0], p.q[1], p.q[2]);
  const Eigen::Vector3d t = -(qw.normalized().toRotationMatrix() * mount_F_m);
  p.t_m << wire_mm(t.x()), wire_mm(t.y()), wire_mm(t.z());
  p.focal_length_px = wire(focal_length_px);
  p.principal_point_px << wire(0.5 * (width_px - 1)), wire(0.5 * (height_px - 1));
  p.distortion = wire(distortion);
  p.image_width_px = width_px;
  p.image_height_px = height_px;
  return p;
}

double focal_length_to_see(const SslCameraParameters& camera, const std::vector<Eigen::Vector3d>& points_F_m,
                           double margin_px) {
  // With focal length 1 and the principal point at 0, a pixel is p_d itself,
  // which does not depend on the focal length: each point bounds it linearly.
  SslCameraParameters unit = camera;
  unit.focal_length_px = 1.0;
  unit.principal_point_px.setZero();
  const SslCameraModel m(unit);
  const Eigen::Vector2d pp = camera.principal_point_px;
  const Eigen::Vector2d lo = pp - Eigen::Vector2d::Constant(-0.5 + margin_px);
  const Eigen::Vector2d hi =
      Eigen::Vector2d(camera.image_width_px - 0.5 - margin_px, camera.image_height_px - 0.5 - margin_px) - pp;
  double f = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : points_F_m) {
    const std::optional<Eigen::Vector2d> d = m.project(p);
    if (!d) throw std::invalid_argument("focal_length_to_see: a point the camera cannot see at any focal length");
    for (int a = 0; a < 2; ++a) {
      if ((*d)[a] > 0.0) f = std::min(f, hi[a] / (*d)[a]);
      if ((*d)[a] < 0.0) f = std::min(f, lo[a] / -(*d)[a]);
    }
  }
  return f;
}

std::vector<RigCamera> overhead_rig(const RigLayout& g) {
  if (g.columns < 1 || g.rows < 1) throw std::invalid_argument("overhead_rig: needs at least one column and row");
  std::vector<RigCamera> rig;
  const double cw = g.floor_length_m / g.columns, ch = g.floor_width_m / g.rows;
  for (int iy = 0; iy < g.rows; ++iy) {
    for (int ix = 0; ix < g.columns; ++ix) {
      RigCamera c;
      if (g.columns == 2 && g.rows == 2) {
        const int grsim[2][2] = {{2, 1}, {3, 0}};  // [iy][ix]
        c.camera_id = grsim[iy][ix];
      } else {
        c.camera_id = iy * g.columns + ix;
      }
      c.cell_min_m << -0.5 * g.floor_length_m + ix * cw, -0.5 * g.floor_width_m + iy * ch;
      c.cell_max_m = c.cell_min_m + Eigen::Vector2d(cw, ch);
      const Eigen::Vector2d centre = 0.5 * (c.cell_min_m + c.cell_max_m);
      // A mounting is never exact: the camera hangs up to 15 cm off its
      // cell's centre and a few cm off the nominal height, aims at the cell's
      // centre (so it is tilted by about 2 degrees) and is twisted by up to
      // about a degree about its axis. Fixed per camera index, so the same
      // rig every run.
      const double i = c.camera_id;
      const Eigen::Vector3d mount(centre.x() + 0.15 * std::cos(2.4 * i + 0.5),
                                  centre.y() + 0.15 * std::sin(2.4 * i + 0.5), g.height_m + 0.04 * std::cos(1.3 * i));
      const Eigen::Vector3d look_at(centre.x(), centre.y(), 0.0);
      // The image's long side along the cell's long side.
      const double twist = 0.02 * std::sin(1.7 * i + 0.3);
      const bool landscape = (cw >= ch) == (g.width_px >= g.height_px);
      const Eigen::Vector3d along = landscape ? Eigen::Vector3d(1, 0, 0) : Eigen::Vector3d(0, 1, 0);
      const Eigen::Vector3d across = landscape ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(-1, 0, 0);
      const Eigen::Vector3d image_x = std::cos(twist) * along + std::sin(twist) * across;
      // The cell grown by the overlap must be in view, at every height up to
      // a robot's top (higher points at the edge project further out).
      std::vector<Eigen::Vector3d> edge;
      const Eigen::Vector2d lo = c.cell_min_m - Eigen::Vector2d::Constant(g.overlap_m);
      const Eigen::Vector2d hi = c.cell_max_m + Eigen::Vector2d::Constant(g.overlap_m);
      const int n = 32;  // dense: barrel distortion bends the edges outwards
      for (int k = 0; k <= n; ++k) {
        const double s = static_cast<double>(k) / n;
        for (double z : {0.0, g.see_up_to_height_m}) {
          edge.emplace_back(lo.x() + s * (hi.x() - lo.x()), lo.y(), z);
          edge.emplace_back(lo.x() + s * (hi.x() - lo.x()), hi.y(), z);
          edge.emplace_back(lo.x(), lo.y() + s * (hi.y() - lo.y()), z);
          edge.emplace_back(hi.x(), lo.y() + s * (hi.y() - lo.y()), z);
        }
      }
      const SslCameraParameters draft =
          aim_camera(mount, look_at, image_x, 1.0, g.distortion, g.width_px, g.height_px);
      // 2 px of margin absorb the float rounding of the focal length.
      const double f = focal_length_to_see(draft, edge, 2.0);
      c.parameters = aim_camera(mount, look_at, image_x, f, g.distortion, g.width_px, g.height_px);
      rig.push_back(c);
    }
  }
  std::sort(rig.begin(), rig.end(), [](const RigCamera& a, const RigCamera& b) { return a.camera_id < b.camera_id; });
  return rig;
}

}  // namespace vigil::sim
