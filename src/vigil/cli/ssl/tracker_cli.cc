#include "vigil/cli/ssl/tracker_cli.h"

#include "vigil/ssl/sources/config/tracker_config.h"

#include <fmt/format.h>

#include <cmath>

namespace vigil::cli {

TrackerOptions tracker_options_from(const std::string& config_path) {
  return config_path.empty() ? TrackerOptions{} : load_tracker_options(config_path);
}

std::string tracker_summary(const Tracker& t) {
  const TrackerCounters& c = t.counters();
  std::string s;
  s += fmt::format("tracker: {} camera frames in {} instants; {} ball tracks started, {} kicks, {} predicted bounces, "
                   "{} primary switches\n",
                   c.frames, c.steps, c.ball_tracks_created, c.kicks, c.bounces_predicted, c.primary_switches);
  const BallModelChipFixedLoss& cm = t.data().chip_model;
  const ChipDampingEstimate& ce = t.data().chip_damping;
  s += fmt::format("chips: {} detected, {} flights from reported heights ({} restarted in the air); flights "
                   "(chips and hops off walls): {} landed, {} lost in the air, {} set right from a hop's own sightings; bounce damping in use z {:.2f}, xy first {:.2f}, xy other {:.2f} ({} / {} / {} bounces "
                   "measured)\n",
                   c.chips_detected, c.flights_from_heights, c.flights_restarted, c.chip_landings,
                   c.chip_flights_aborted, c.flights_refitted, cm.damping_z,
                   cm.damping_xy_first_hop,
                   cm.damping_xy_other_hops, ce.z_n, ce.xy_first_n, ce.xy_other_n);
  const FlightDecelerationEstimate& fd = t.data().flight_decel;
  s += fmt::format("flight braking: {:.3f} +- {:.3f} m/s^2 from {} hops fitted{}\n", fd.decel_m_s2(),
                   fd.along.standard_error(), fd.hops(),
                   fd.hops() >= t.options().chips.learn_flight_decel_after && t.options().chips.learn_flight_decel_after > 0
                       ? " (in use)"
                       : " (not yet in use)");
  const FieldWalls& w = t.data().walls;
  std::string faces;
  static constexpr const char* kWallNames[] = {"+x", "-x", "+y", "-y", "+x goal", "-x goal"};
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    const FieldWalls::Wall& wall = w.walls[k];
    const char* state = wall.state == WallState::kKnown ? "known" : wall.state == WallState::kUnknown ? "beyond" : "presumed";
    faces += fmt::format("{}{} {:.3f} m {}", k ? ", " : "", kWallNames[k], wall.state == WallState::kUnknown ? wall.farthest_m : wall.face_m, state);
  }
  s += fmt::format("walls: {} bounces, {} followed as hops; {}\n", c.wall_bounces, c.wall_hops, faces);
  s += fmt::format("input problems: {} duplicate frames, {} late frames folded in, {} too late (dropped), "
                   "{} time-jump resets, {} invalid detections, {} frames from cameras beyond {}, "
                   "{} duplicate robot ids, {} ball observations dropped\n",
                   c.duplicate_frames, c.late_frames_folded_in, c.late_frames_dropped, c.time_jump_resets,
                   c.invalid_detections, c.unknown_camera_frames, kMaxCameras, c.duplicate_robot_detections,
                   c.ball_observations_dropped);
  for (int slot = 0; slot < kMaxCameras; ++slot) {
    const CameraState& cam = t.cameras().camera(slot);
    if (cam.camera_id < 0 || cam.frames == 0) continue;
    std::string latency = "unknown";
    if (cam.latency_samples > 0) {
      // Receive time minus t_capture: latency when vision stamps Unix time,
      // an offset between clocks otherwise (grSim stamps simulated time).
      latency = std::abs(cam.latency_mean_s) < 10.0
                    ? fmt::format("{:.1f} ms (min {:.1f}, max {:.1f})", 1e3 * cam.latency_mean_s,
                                  1e3 * cam.latency_min_s, 1e3 * cam.latency_max_s)
                    : fmt::format("unknown: vision stamps another clock than ours (a simulator's time), "
                                  "receive - t_capture is {:.3f} s on average and varied by {:.1f} ms (that "
                                  "clock's drift and the latency's jitter)",
                                  cam.latency_mean_s, 1e3 * (cam.latency_max_s - cam.latency_min_s));
    }
    s += fmt::format("camera {}: {} frames, {:.1f} Hz, centre {}, latency {}\n", cam.camera_id, cam.frames,
                     cam.frame_interval_s > 0 ? 1.0 / cam.frame_interval_s : 0.0,
                     cam.calibrated ? fmt::format("({:.2f}, {:.2f}, {:.2f}) m from calibration", cam.p_FC_m.x(),
                                                  cam.p_FC_m.y(), cam.p_FC_m.z())
                                    : std::string("learned from detections"),
                     latency);
  }
  const BallModelStraightTwoPhase& m = t.ball_model();
  const int slide_after = t.options().chips.learn_slide_after;
  s += fmt::format("ball model in use: acc_slide {:.2f} m/s^2{}, acc_roll {:.3f} m/s^2{}, k_switch {:.2f}\n",
                   m.acc_slide_m_s2,
                   slide_after > 0 && t.data().slide.kicks() >= slide_after
                       ? fmt::format(" (learned from {} kicks)", t.data().slide.kicks())
                       : std::string(" (published or default)"),
                   m.acc_roll_m_s2,
                   t.data().deceleration.ready(t.options().deceleration)
                       ? fmt::format(" (learned from {} rolling segments)", t.data().deceleration.segments())
                       : std::string(" (published or default)"),
                   m.k_switch);
  return s;
}

}  // namespace vigil::cli
