// SSL-Vision's camera model, exactly as ssl-wire.md (1.5) states it, and
// the overhead camera rigs the simulator hangs over the field.
//
//   p_C = R(q) * p_F + t                    field -> camera axes (x right
//                                           and y down in the image, z along
//                                           the optical axis)
//   p_u = (p_C.x, p_C.y) / p_C.z            undistorted, normalised
//   r_u = r_d * (1 + distortion * r_d^2)    one radial coefficient; p_d is
//                                           p_u scaled to radius r_d
//   pixel = focal_length * p_d + principal_point
//
// Projecting needs r_d from r_u (a cubic, solved by Newton's method, which
// converges monotonically for either sign of the coefficient);
// back-projecting needs only the formula itself. SSL-Vision reports every
// object where the camera ray through its pixel meets the plane of the
// object's assumed height, which is why a flying ball appears at a different
// place in each camera.
#pragma once

#include "vigil/ssl/measurements/field_geometry.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace vigil::sim {

class SslCameraModel {
 public:
  explicit SslCameraModel(const SslCameraParameters& p);

  const SslCameraParameters& parameters() const { return p_; }
  /// Field -> camera rotation, from the normalised quaternion.
  const Eigen::Matrix3d& R_CF() const { return R_CF_; }
  /// Camera centre in the field frame, -R^T t.
  const Eigen::Vector3d& centre_F_m() const { return centre_F_m_; }

  /// The pixel of a field point, or nothing when it is not in front of the
  /// camera or beyond the radius the distortion can map (negative
  /// coefficients only). The pixel may lie outside the image.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_F_m) const;
  /// Where the ray through a pixel meets the plane z = z_F_m; nothing when the
  /// ray does not reach it in front of the camera.
  std::optional<Eigen::Vector3d> back_project(const Eigen::Vector2d& pixel, double z_F_m) const;
  /// Inside the sensor: pixel centres run from 0 to width - 1, so the image
  /// spans [-0.5, width - 0.5). Without an image size, every pixel is.
  bool in_image(const Eigen::Vector2d& pixel) const;

  /// The radial model and its inverse (normalised coordinates).
  double undistorted_radius(double r_d) const { return r_d * (1.0 + p_.distortion * r_d * r_d); }
  std::optional<double> distorted_radius(double r_u) const;

 private:
  SslCameraParameters p_;
  Eigen::Matrix3d R_CF_;
  Eigen::Vector3d centre_F_m_;
};

/// The parameters of a camera hanging at mount_F_m and looking at
/// look_at_F_m, with the image's x axis as close to image_x_F as the view
/// allows, principal point at the image centre. Everything is rounded to
/// what the wire carries (float, mm), so that the published calibration is
/// exactly the one that produced the detections.
SslCameraParameters aim_camera(const Eigen::Vector3d& mount_F_m, const Eigen::Vector3d& look_at_F_m,
                               const Eigen::Vector3d& image_x_F, double focal_length_px, double distortion,
                               int width_px, int height_px);

/// The largest focal length (the finest ground resolution) at which every
/// given point falls inside the image, margin_px from its border.
double focal_length_to_see(const SslCameraParameters& camera, const std::vector<Eigen::Vector3d>& points_F_m,
                           double margin_px);

/// Cameras in a columns x rows grid over the floor (the field and its
/// margins), each seeing its cell grown by overlap_m on every side, hung
/// about height_m above its cell with the small offsets, tilts and twists a
/// real mounting has (fixed, not random: a venue's cameras do not move
/// between seeds).
struct RigLayout {
  double floor_length_m = 13.4;  // Division A with its margins (ssl-wire.md, 4)
  double floor_width_m = 10.4;
  int columns = 2, rows = 2;     // 2 x 2 for Division B, 4 x 2 for Division A
  double height_m = 4.0;
  double overlap_m = 0.2;
  double see_up_to_height_m = 0.15;  // a robot's top at the cell's edge is still in view
  double distortion = 0.1;           // barrel (the spec's sign): a wide lens
  int width_px = 1280, height_px = 1024;
};

struct RigCamera {
  int camera_id = 0;
  SslCameraParameters parameters;
  Eigen::Vector2d cell_min_m, cell_max_m;  // the part of the floor it is for
};

/// Camera ids follow grSim's quadrant order for 2 x 2 (0 = +x+y, 1 = +x-y,
/// 2 = -x-y, 3 = -x+y) and run row by row from -x-y otherwise.
std::vector<RigCamera> overhead_rig(const RigLayout& layout);

}  // namespace vigil::sim
