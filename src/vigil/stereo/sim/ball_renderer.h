// Renders what a camera of the juggling rig sees: the paper's structured
// scene, white balls lit by a lamp against black cloth, as an 8-bit grey
// image of one exposure.
//
// Each ball is ray-cast: for every pixel near a ball's projection (and only
// there), the ray through the pixel (distortion undone exactly, from a
// per-camera table of undistorted directions) is intersected with each
// sphere, the nearest hit is shaded Lambertian plus ambient. Perspective,
// distortion and depth order are therefore right by construction. Several
// sub-exposures, each at its own time and sub-pixel offset, are averaged:
// that is both the motion blur and the anti-aliasing (each pixel cycles
// through the offsets from its own phase, so that the offset is not tied to
// the time and a moving ball's centroid does not lean along its motion). Sensor noise is
// Gaussian, added to every pixel after rounding-free accumulation; a few
// small bright distractors (static specular glints and one moving glint)
// make the "white blob" test less trivial.
#pragma once

#include "vigil/stereo/cameras/camera_rig.h"
#include "vigil/stereo/sim/juggle_scenario.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <limits>
#include <vector>

namespace vigil::sim {

struct RenderOptions {
  double background_dn = 14.0;  // black cloth under halogen light: not quite 0
  double ball_dn = 235.0;       // a fully lit ball, leaving headroom for noise
  /// Share of a ball's brightness that is ambient (room light, the cloth's
  /// bounce): the side away from the lamp is still this bright, so a fixed
  /// threshold between background and ambient sees the whole ball.
  double ambient = 0.35;
  /// Direction towards the lamp (need not be unit): from the cameras' side
  /// and above, as the paper's halogen lamps.
  Eigen::Vector3d light_W{0.25, -1.0, 0.8};
  double noise_sigma_dn = 2.0;
  /// Samples per pixel: at least min_samples (spatial anti-aliasing of a
  /// still ball), more when a ball moves, so that consecutive sub-exposures
  /// are at most blur_step_px apart in the image, up to max_samples.
  int min_samples = 4;
  int max_samples = 48;
  double blur_step_px = 0.4;
  /// Static specular glints per camera (random positions, a few pixels wide)
  /// and whether one glint moves (a reflection on the moving robot arm).
  int static_spots = 3;
  bool moving_spot = true;
  double spot_sigma_px = 1.2;
  double spot_peak_dn = 220.0;
};

/// A small bright Gaussian spot in one camera's image. It moves on an
/// ellipse: centre + (orbit.x cos(w t + phase), orbit.y sin(w t + phase)).
struct ImageSpot {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d orbit_px = Eigen::Vector2d::Zero();  // zero: static
  double omega_rad_s = 0.0;
  double phase_rad = 0.0;
  double sigma_px = 1.2;
  double peak_dn = 220.0;
  Eigen::Vector2d at(double t_s) const;
};

/// Where one ball is in one camera at one time.
struct BallProjection {
  int ball = 0;
  bool present = false;   // the truth knows the ball (false: lost in capture)
  bool in_front = false;  // in front of the camera
  Eigen::Vector2d pixel = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  double radius_px = 0.0;  // apparent radius of the ball's image
  double depth_m = 0.0;    // distance from the camera centre
  bool in_view = false;    // the centre's pixel is inside the image
  /// A nearer ball's image overlaps this one's: part of it is hidden.
  bool occluded = false;
  /// Another ball's image touches or overlaps this one's (either order):
  /// a window on either sees one merged blob.
  bool merged = false;
};

/// What render() did, for speed reports.
struct RenderStats {
  int samples = 0;          // per pixel near balls
  long pixels_cast = 0;     // rays cast: pixels near objects x samples
  int rects = 0;            // object rectangles (balls and glints)
};

class BallRenderer {
 public:
  /// Validates options (throws std::invalid_argument naming the bad one).
  /// `seed` fixes the glints and every frame's noise.
  BallRenderer(CameraRig rig, RenderOptions options, std::uint64_t seed);

  const CameraRig& rig() const { return rig_; }
  const RenderOptions& options() const { return options_; }
  const std::vector<ImageSpot>& spots(int camera) const { return cameras_[camera].spots; }

  /// Renders camera `camera`'s image for the exposure [t0_s, t0_s + exposure_s]
  /// into `image` (made CV_8UC1 of the camera's size). The noise depends on
  /// (seed, camera, frame) only, so frames can be rendered in any order, and
  /// different cameras from different threads (a camera's table of ray
  /// directions is filled on first use). exposure_s = 0 renders an instant.
  RenderStats render(const JuggleScenario& scene, int camera, std::int64_t frame, double t0_s, double exposure_s,
                     cv::Mat& image);

  /// Every ball's projection into camera `camera` at t_s, with depth order.
  std::vector<BallProjection> project(const JuggleScenario& scene, int camera, double t_s) const;

 private:
  struct CameraData {
    std::vector<ImageSpot> spots;
    // Undistorted normalised image coordinates at pixel corners, a
    // (width + 1) x (height + 1) grid, filled a row at a time when needed.
    std::vector<float> corner_xy;
    std::vector<char> corner_row_done;
    // Which render last cast each pixel (render() counts in stamp_now).
    std::vector<std::uint32_t> stamp;
    std::uint32_t stamp_now = 0;
  };
  void ensure_corner_rows(int camera, int y0, int y1);

  CameraRig rig_;
  RenderOptions options_;
  std::uint64_t seed_;
  std::vector<CameraData> cameras_;
  std::vector<float> normal_quantiles_;     // 65536 standard normal quantiles
  std::vector<std::uint8_t> background_lut_;  // background + noise, rounded
};

}  // namespace vigil::sim
