#include "vigil/ssl/association/camera_registry.h"

#include <algorithm>
#include <cmath>

namespace vigil {

void CameraRegistry::set_calibration(const FieldGeometry& geometry) {
  for (const CameraCalibration& calib : geometry.cameras) {
    if (!calib.p_FC_m) continue;
    const int slot = slot_of(calib.camera_id);
    if (slot < 0) continue;
    cameras_[slot].calibrated = true;
    cameras_[slot].p_FC_m = *calib.p_FC_m;
  }
}

int CameraRegistry::find_slot(int camera_id) const {
  for (int i = 0; i < kMaxCameras; ++i)
    if (cameras_[i].camera_id == camera_id) return i;
  return -1;
}

int CameraRegistry::slot_of(int camera_id) {
  if (const int s = find_slot(camera_id); s >= 0) return s;
  for (int i = 0; i < kMaxCameras; ++i) {
    if (cameras_[i].camera_id < 0) {
      cameras_[i] = CameraState{};
      cameras_[i].camera_id = camera_id;
      return i;
    }
  }
  return -1;
}

void CameraRegistry::observe(int slot, const CameraFrame& frame) {
  CameraState& c = cameras_[slot];
  auto learn = [&](const Eigen::Vector2d& p) {
    c.seen_min_m = c.seen_min_m.cwiseMin(p);
    c.seen_max_m = c.seen_max_m.cwiseMax(p);
    c.seen_sum_m += p;
    ++c.detections;
  };
  for (const BallDetection& b : frame.balls) learn(b.p_F_m);
  for (const RobotDetection& r : frame.robots) learn(r.p_F_m);

  if (c.frames > 0 && frame.t_capture_s > c.last_t_capture_s) {
    const double dt = frame.t_capture_s - c.last_t_capture_s;
    c.frame_interval_s = c.frame_interval_s == 0.0 ? dt : 0.95 * c.frame_interval_s + 0.05 * dt;
  }
  if (std::isfinite(frame.t_receive_s)) {
    const double latency = frame.t_receive_s - frame.t_capture_s;
    ++c.latency_samples;
    c.latency_mean_s += (latency - c.latency_mean_s) / static_cast<double>(std::min<std::uint64_t>(c.latency_samples, 200));
    c.latency_min_s = std::min(c.latency_min_s, latency);
    c.latency_max_s = std::max(c.latency_max_s, latency);
  }
  ++c.frames;
  c.last_frame_number = frame.frame_number;
  c.last_t_capture_s = std::max(c.last_t_capture_s, frame.t_capture_s);
}

bool CameraRegistry::has_centre(const CameraState& c) const {
  return c.calibrated || c.detections >= static_cast<std::uint64_t>(options_.min_detections_for_coverage);
}

Eigen::Vector2d CameraRegistry::centre_xy(const CameraState& c) const {
  if (c.calibrated) return c.p_FC_m.head<2>();
  return c.seen_sum_m / static_cast<double>(std::max<std::uint64_t>(c.detections, 1));
}

DutyZone CameraRegistry::duty_zone(int slot, TimeS now_s) const {
  DutyZone zone;
  zone.max_confidence = options_.max_confidence;
  zone.alpha_per_m = options_.alpha_per_m;
  const CameraState& me = cameras_[slot];
  if (!has_centre(me)) return zone;
  const Eigen::Vector2d ci = centre_xy(me);
  for (int j = 0; j < kMaxCameras; ++j) {
    const CameraState& other = cameras_[j];
    if (j == slot || !other.active(now_s, options_) || !has_centre(other)) continue;
    const Eigen::Vector2d cj = centre_xy(other);
    const Eigen::Vector2d n = cj - ci;
    const double len = n.norm();
    if (len < 1e-6) continue;
    zone.planes[zone.n++] = DutyZone::HalfPlane{0.5 * (ci + cj), n / len};
  }
  return zone;
}

bool CameraRegistry::covers(int slot, const Eigen::Vector2d& p_F_m, TimeS now_s) const {
  const CameraState& c = cameras_[slot];
  if (c.detections >= static_cast<std::uint64_t>(options_.min_detections_for_coverage)) {
    const Eigen::Vector2d m = Eigen::Vector2d::Constant(options_.coverage_margin_m);
    return (p_F_m.array() >= (c.seen_min_m - m).array()).all() &&
           (p_F_m.array() <= (c.seen_max_m + m).array()).all();
  }
  return duty_zone(slot, now_s).distance_outside(p_F_m) <= 0.0;
}

bool CameraRegistry::covered_by_any(const Eigen::Vector2d& p_F_m, TimeS now_s) const {
  for (int i = 0; i < kMaxCameras; ++i)
    if (cameras_[i].active(now_s, options_) && covers(i, p_F_m, now_s)) return true;
  return false;
}

std::uint32_t CameraRegistry::active_mask(TimeS now_s) const {
  std::uint32_t mask = 0;
  for (int i = 0; i < kMaxCameras; ++i)
    if (cameras_[i].active(now_s, options_)) mask |= 1u << i;
  return mask;
}

}  // namespace vigil
