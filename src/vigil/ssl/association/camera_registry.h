// What vigil knows about each camera: where it hangs (from the geometry's
// calibration, or learned from where it sees things), which part of the
// field it covers, how often it sends, and how late its packets arrive.
//
// Duty zones (paper 001, section 4.1): camera i's duty zone is the set of
// field points closer to its centre than to any other camera's centre (the
// Voronoi cell of the centres). A detection in the duty zone gets the full
// confidence MC; outside, exp(-alpha * d) with d its distance to the zone.
// That works for any number and layout of cameras, not only quadrants.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/measurements/camera_frame.h"
#include "vigil/ssl/measurements/field_geometry.h"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace vigil {

constexpr int kMaxCameras = 16;

struct CameraRegistryOptions {
  double max_confidence = 1.0;           // MC of paper 001
  double alpha_per_m = 10.0;             // exp(-alpha d): 0.1 m outside -> 0.37
  double assumed_height_m = 4.0;         // camera height when no calibration says
  double coverage_margin_m = 0.05;       // grows the learned coverage box
  int min_detections_for_coverage = 30;  // before that, the duty zone stands in
  double inactive_after_s = 1.0;         // a camera silent this long is gone
};

struct CameraState {
  int camera_id = -1;  // -1: slot unused
  bool calibrated = false;
  Eigen::Vector3d p_FC_m = Eigen::Vector3d::Zero();  // centre (calibrated or learned)

  // Coverage learned from detections (axis-aligned box).
  Eigen::Vector2d seen_min_m{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Eigen::Vector2d seen_max_m{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  Eigen::Vector2d seen_sum_m = Eigen::Vector2d::Zero();
  std::uint64_t detections = 0;

  // Timing.
  std::uint64_t frames = 0;
  std::uint32_t last_frame_number = 0;
  TimeS last_t_capture_s = -std::numeric_limits<double>::infinity();
  double frame_interval_s = 0.0;  // exponential average of t_capture steps
  // Receive time minus t_capture: true latency when both clocks are Unix
  // time (real SSL-Vision), a clock offset plus latency otherwise (grSim).
  double latency_mean_s = 0.0;
  double latency_min_s = std::numeric_limits<double>::infinity();
  double latency_max_s = -std::numeric_limits<double>::infinity();
  std::uint64_t latency_samples = 0;

  bool active(TimeS now_s, const CameraRegistryOptions& o) const {
    return camera_id >= 0 && now_s - last_t_capture_s < o.inactive_after_s;
  }
};

/// One camera's duty zone at one instant, as the half-planes "closer to me
/// than to camera j" of its active neighbours: computed once per camera
/// frame (CameraRegistry::duty_zone) and then asked for each of the frame's
/// detections, instead of walking every camera slot per detection.
struct DutyZone {
  struct HalfPlane {
    Eigen::Vector2d mid_m;  // halfway between the two centres
    Eigen::Vector2d unit;   // from this camera's centre towards the other's
  };
  std::array<HalfPlane, kMaxCameras> planes{};
  int n = 0;
  double max_confidence = 1.0;
  double alpha_per_m = 10.0;

  /// Distance from p to the Voronoi cell: the largest violation of any
  /// half-plane is the exact distance when one is violated and a close
  /// lower bound near the cell's corners. 0 inside.
  double distance_outside(const Eigen::Vector2d& p_F_m) const {
    double worst = 0.0;
    for (int k = 0; k < n; ++k) worst = std::max(worst, (p_F_m - planes[k].mid_m).dot(planes[k].unit));
    return worst;
  }
  /// Paper 001 eq. (1): MC inside, exp(-alpha d) outside.
  double confidence(const Eigen::Vector2d& p_F_m) const {
    const double d = distance_outside(p_F_m);
    return d <= 0.0 ? max_confidence : std::exp(-alpha_per_m * d);
  }
};

class CameraRegistry {
 public:
  explicit CameraRegistry(CameraRegistryOptions options = {}) : options_(options) {}

  /// Takes camera centres from a geometry packet (replaces learned ones).
  void set_calibration(const FieldGeometry& geometry);

  /// Slot of a camera id, creating it; -1 when all kMaxCameras slots are
  /// taken (the caller counts and drops the frame).
  int slot_of(int camera_id);
  int find_slot(int camera_id) const;

  /// Learns coverage, frame rate and latency from one frame.
  void observe(int slot, const CameraFrame& frame);

  /// Camera slot's duty zone among the cameras active at now_s (a camera
  /// without a centre yet has no zone: everywhere is inside).
  DutyZone duty_zone(int slot, TimeS now_s) const;

  /// Paper 001 eq. (1): MC inside camera slot's duty zone, exp(-alpha d) outside.
  double duty_confidence(int slot, const Eigen::Vector2d& p_F_m, TimeS now_s) const {
    return duty_zone(slot, now_s).confidence(p_F_m);
  }

  /// Whether camera slot should see an object at p (inside what it covers).
  bool covers(int slot, const Eigen::Vector2d& p_F_m, TimeS now_s) const;

  /// Whether any active camera covers p.
  bool covered_by_any(const Eigen::Vector2d& p_F_m, TimeS now_s) const;

  /// Bit mask of the slots active at now_s.
  std::uint32_t active_mask(TimeS now_s) const;

  /// Where camera slot hangs: its calibrated centre, else the middle of what
  /// it has seen at the assumed height (good enough for the ray geometry of
  /// occlusion and ground projections; it is metres above the field).
  Eigen::Vector3d centre(int slot) const {
    const CameraState& c = cameras_[slot];
    if (c.calibrated) return c.p_FC_m;
    if (c.detections == 0) return Eigen::Vector3d(0.0, 0.0, options_.assumed_height_m);
    const Eigen::Vector2d mid = (c.seen_min_m + c.seen_max_m) / 2.0;
    return Eigen::Vector3d(mid.x(), mid.y(), options_.assumed_height_m);
  }

  const CameraState& camera(int slot) const { return cameras_[slot]; }
  const CameraRegistryOptions& options() const { return options_; }

 private:
  bool has_centre(const CameraState& c) const;
  Eigen::Vector2d centre_xy(const CameraState& c) const;

  CameraRegistryOptions options_;
  std::array<CameraState, kMaxCameras> cameras_{};
};

}  // namespace vigil
