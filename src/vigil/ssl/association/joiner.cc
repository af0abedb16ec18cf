#include "vigil/ssl/association/joiner.h"

#include <cmath>

namespace vigil {
namespace {

// Adds one detection to the observation it joins, or starts a new one.
template <typename Joined, typename SameObject, typename Merge>
std::size_t join_into(std::vector<Joined>& joined, std::uint32_t camera_bit, const Joined& candidate,
               double radius_m, SameObject same_object, Merge merge) {
  Joined* best = nullptr;
  double best_d = radius_m;
  for (Joined& j : joined) {
    if ((j.camera_mask & camera_bit) != 0 || !same_object(j)) continue;  // never join a camera with itself
    const double d = (j.p_F_m - candidate.p_F_m).norm();
    if (d < best_d) {
      best_d = d;
      best = &j;
    }
  }
  if (best == nullptr) {
    joined.push_back(candidate);
    return joined.size() - 1;
  }
  merge(*best, candidate);
  return static_cast<std::size_t>(best - joined.data());
}

}  // namespace

void join_frames(std::span<const SlottedFrame> frames, const CameraRegistry& cameras, const JoinerOptions& options,
                 JoinedStep& out) {
  out.clear();
  double t_sum = 0.0;
  for (const SlottedFrame& sf : frames) t_sum += sf.frame->t_capture_s;
  const TimeS t_s = frames.empty() ? 0.0 : t_sum / static_cast<double>(frames.size());
  out.t_s = t_s;
  for (const SlottedFrame& sf : frames) {
    const std::uint32_t bit = 1u << sf.slot;
    out.camera_mask |= bit;
    const DutyZone zone = cameras.duty_zone(sf.slot, t_s);
    for (const BallDetection& b : sf.frame->balls) {
      JoinedBall c;
      c.p_F_m = b.p_F_m;
      c.weight = zone.confidence(b.p_F_m);
      c.z_m = b.z_m;
      c.camera_mask = bit;
      const std::size_t into = join_into(
          out.balls, bit, c, options.ball_join_radius_m, [](const JoinedBall&) { return true; },
          [&](JoinedBall& into, const JoinedBall& add) {
            if (options.fuse) {
              const double w = into.weight + add.weight;
              into.p_F_m = (into.weight * into.p_F_m + add.weight * add.p_F_m) / w;
              into.weight = w;
            } else if (add.weight > into.weight) {
              into.p_F_m = add.p_F_m;
              into.weight = add.weight;
            }
            if (std::isnan(into.z_m)) into.z_m = add.z_m;
            into.camera_mask |= add.camera_mask;
          });
      out.ball_sightings.push_back(BallSighting{b.p_F_m, sf.slot, static_cast<int>(into), b.z_m});
    }
    for (const RobotDetection& r : sf.frame->robots) {
      JoinedRobot c;
      c.team = r.team;
      c.id = r.id;
      c.p_F_m = r.p_F_m;
      c.orientation_rad = r.orientation_rad;
      c.weight = zone.confidence(r.p_F_m);
      c.camera_mask = bit;
      join_into(
          out.robots, bit, c, options.robot_join_radius_m,
          [&](const JoinedRobot& j) { return j.team == r.team && j.id == r.id; },
          [&](JoinedRobot& into, const JoinedRobot& add) {
            const double w = into.weight + add.weight;
            if (options.fuse) {
              into.p_F_m = (into.weight * into.p_F_m + add.weight * add.p_F_m) / w;
              // Orientation: weighted mean on the circle, not of the raw angles.
              if (std::isnan(into.orientation_rad)) {
                into.orientation_rad = add.orientation_rad;
              } else if (!std::isnan(add.orientation_rad)) {
                const double s = into.weight * std::sin(into.orientation_rad) + add.weight * std::sin(add.orientation_rad);
                const double c2 = into.weight * std::cos(into.orientation_rad) + add.weight * std::cos(add.orientation_rad);
                into.orientation_rad = std::atan2(s, c2);
              }
              into.weight = w;
            } else if (add.weight > into.weight) {
              into.p_F_m = add.p_F_m;
              into.orientation_rad = add.orientation_rad;
              into.weight = add.weight;
            }
            into.camera_mask |= add.camera_mask;
          });
    }
  }
}

}  // namespace vigil
