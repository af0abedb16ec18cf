// The default stereo rig for the juggling simulator: two 1280 x 1024 cameras
// about 2.4 m in front of the juggling volume, 1 m apart, tilted down a little
// and converging on it, with realistic (slightly different) intrinsics and
// mild barrel distortion. The top of their view is about 1.95 m above the
// floor at the volume, so the paper's high juggles leave it.
#pragma once

#include "vigil/stereo/cameras/camera_rig.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>

namespace vigil::sim {

struct JuggleRigOptions {
  /// Image size. The intrinsics are given for 1280 x 1024 and scaled by
  /// width / 1280, so another size keeps the horizontal field of view.
  int width_px = 1280;
  int height_px = 1024;
  /// The point both optical axes pass through (the juggling volume's middle).
  Eigen::Vector3d p_W_target{0.0, 0.0, 0.9};
  /// Horizontal distance from the target to the cameras' line, along -y.
  double distance_m = 2.35;
  double baseline_m = 1.0;
  double camera_height_m = 1.35;
  /// Scales both cameras' focal lengths (1.0: about 1100 px at 1280 wide).
  double focal_scale = 1.0;
  /// Scales the distortion coefficients (0 gives ideal pinholes).
  double distortion_scale = 1.0;
};

/// Cameras "left" (index 0, at -x) and "right" (index 1, at +x).
CameraRig make_juggle_rig(const JuggleRigOptions& options = {});

/// Options whose rig sees every corner of `box_W` with `margin_px` to spare:
/// the target is the box's centre, the cameras stand back along -y (and rise
/// with the distance, to keep a gentle downward tilt) until all corners
/// project inside both images.
JuggleRigOptions juggle_rig_for_volume(const Eigen::AlignedBox3d& box_W, JuggleRigOptions base = {},
                                       double margin_px = 40.0);

/// Rotation world -> camera (x_cam = R x_world + t) of a camera at p_W_camera
/// looking at p_W_target, image x to the right and image y down (world z up).
Eigen::Matrix3d look_at_rotation(const Eigen::Vector3d& p_W_camera, const Eigen::Vector3d& p_W_target);

}  // namespace vigil::sim
