#include "vigil/stereo/sim/juggle_rig.h"

#include <Eigen/Dense>

#include <cmath>
#include <stdexcept>

namespace vigil::sim {
namespace {

// Intrinsics at 1280 x 1024 of two cameras of one model: the focal lengths
// and principal points differ by a few pixels and the lenses a little, as two
// calibrations of real units would. About 60 deg horizontal field of view.
struct Intrinsics {
  const char* name;
  double fx, fy, cx, cy;
  std::array<double, 5> D;
};
constexpr Intrinsics kLeft{"left", 1102.0, 1101.2, 643.2, 508.7, {-0.118, 0.082, 4.0e-4, -3.0e-4, 0.0}};
constexpr Intrinsics kRight{"right", 1096.5, 1097.1, 636.4, 515.3, {-0.124, 0.090, -2.0e-4, 5.0e-4, 0.0}};
constexpr double kReferenceWidth_px = 1280.0;

PinholeCamera make_camera(const Intrinsics& in, const JuggleRigOptions& o, const Eigen::Vector3d& p_W_camera) {
  if (o.width_px < 16 || o.height_px < 16)
    throw std::invalid_argument("make_juggle_rig: image size " + std::to_string(o.width_px) + " x " +
                                std::to_string(o.height_px) + " px is below 16 x 16");
  const double s = o.width_px / kReferenceWidth_px;
  PinholeCamera c;
  c.name = in.name;
  c.width_px = o.width_px;
  c.height_px = o.height_px;
  // Pixel centres sit at integer coordinates, so the image spans
  // [-0.5, w - 0.5]: the principal point scales about -0.5, and its offset
  // from the image centre is kept (in proportion) for any height.
  const double cx = (in.cx + 0.5) * s - 0.5;
  const double cy = 0.5 * o.height_px - 0.5 + (in.cy - 511.5) * s;
  c.K << in.fx * s * o.focal_scale, 0.0, cx, 0.0, in.fy * s * o.focal_scale, cy, 0.0, 0.0, 1.0;
  for (int i = 0; i < 5; ++i) c.D[i] = in.D[i] * o.distortion_scale;
  c.R = look_at_rotation(p_W_camera, o.p_W_target);
  c.t = -c.R * p_W_camera;
  return c;
}

}  // namespace

Eigen::Matrix3d look_at_rotation(const Eigen::Vector3d& p_W_camera, const Eigen::Vector3d& p_W_target) {
  const Eigen::Vector3d z = (p_W_target - p_W_camera).normalized();
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  if (z.cross(up).norm() < 1e-9) throw std::invalid_argument("look_at_rotation: the camera looks straight up or down");
  const Eigen::Vector3d x = z.cross(up).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                 // image down
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  return R;
}

CameraRig make_juggle_rig(const JuggleRigOptions& o) {
  const Eigen::Vector3d mid(o.p_W_target.x(), o.p_W_target.y() - o.distance_m, o.camera_height_m);
  const Eigen::Vector3d half(0.5 * o.baseline_m, 0.0, 0.0);
  return CameraRig({make_camera(kLeft, o, mid - half), make_camera(kRight, o, mid + half)});
}

JuggleRigOptions juggle_rig_for_volume(const Eigen::AlignedBox3d& box_W, JuggleRigOptions base, double margin_px) {
  if (box_W.isEmpty()) throw std::invalid_argument("juggle_rig_for_volume: empty box");
  base.p_W_target = box_W.center();
  // The default rig's tilt: the cameras stand 0.45 m above the target per
  // 2.35 m of distance.
  const double rise_per_m = 0.45 / 2.35;
  const double depth_half = 0.5 * box_W.sizes().y();
  for (base.distance_m = 1.0 + depth_half; base.distance_m < 100.0; base.distance_m *= 1.04) {
    base.camera_height_m = base.p_W_target.z() + rise_per_m * base.distance_m;
    const CameraRig rig = make_juggle_rig(base);
    bool all_in = true;
    for (int corner = 0; corner < 8 && all_in; ++corner) {
      const Eigen::Vector3d p = box_W.corner(static_cast<Eigen::AlignedBox3d::CornerType>(corner));
      for (const PinholeCamera& c : rig.cameras()) {
        const auto px = c.project(p);
        if (!px || !c.in_image(*px, margin_px)) {
          all_in = false;
          break;
        }
      }
    }
    if (all_in) return base;
  }
  throw std::invalid_argument("juggle_rig_for_volume: no distance up to 100 m shows the whole box");
}

}  // namespace vigil::sim
