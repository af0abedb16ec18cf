#include "vigil/ssl/world/ball_wall_contact.h"

#include <algorithm>
#include <cmath>

namespace vigil {
namespace {

// A ball centre this far past a presumed face (plus the ball's radius) is
// beyond it: more than vision noise and a ball pressed against the wall.
constexpr double kBeyondTolerance_m = 0.02;
// A ball within the goal's width this far behind the goal's back is behind
// the goal, not in it.
constexpr double kBehindGoal_m = 0.03;
// Walls stand at most this far beyond where the geometry puts them
// (grSim's: 0.3 m); a ball further out is outside the wall.
constexpr double kMaxWallOffset_m = 0.5;
constexpr double kGravity_m_s2 = 9.81;

double along(const Eigen::Vector2d& p, int axis, double side) { return side * p[axis]; }

}  // namespace

FieldWalls walls_from_geometry(const FieldGeometry& g, const FieldWalls& learned) {
  FieldWalls w;
  w.half_length_m = 0.5 * g.field_length_m;
  w.goal_half_width_m = 0.5 * g.goal_width_m;
  const double half_width = 0.5 * g.field_width_m;
  w.half_width_m = half_width;
  const double b = g.boundary_width_m;
  w.walls[0] = {0, +1.0, false, w.half_length_m + b};
  w.walls[1] = {0, -1.0, false, w.half_length_m + b};
  w.walls[2] = {1, +1.0, false, half_width + b};
  w.walls[3] = {1, -1.0, false, half_width + b};
  w.walls[4] = {0, +1.0, true, w.half_length_m + g.goal_depth_m};
  w.walls[5] = {0, -1.0, true, w.half_length_m + g.goal_depth_m};
  for (FieldWalls::Wall& wall : w.walls) {
    wall.farthest_m = -wall.face_m;
    wall.published_face_m = wall.face_m;
  }
  w.initialised = true;
  if (!learned.initialised) return w;
  // Geometry is sent again and again: what the balls showed stands as long
  // as the field is the same one.
  bool same_field = std::abs(learned.goal_half_width_m - w.goal_half_width_m) < 1e-3;
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    same_field = same_field && std::abs(learned.walls[k].published_face_m - w.walls[k].published_face_m) < 1e-3;
  if (!same_field) return w;
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    const FieldWalls::Wall& old = learned.walls[k];
    FieldWalls::Wall& now = w.walls[k];
    now.farthest_m = old.farthest_m;
    if (old.state == WallState::kKnown) {
      now.face_m = old.face_m;
      now.state = WallState::kKnown;
    } else if (old.state == WallState::kUnknown && now.farthest_m > now.face_m - kBeyondTolerance_m) {
      now.state = WallState::kUnknown;
    }
  }
  return w;
}

int wall_ahead(const FieldWalls& w, const Eigen::Vector2d& p_m, int axis, double side) {
  if (!w.initialised) return -1;
  const int base = axis == 0 ? (side > 0 ? 0 : 1) : (side > 0 ? 2 : 3);
  if (axis == 0 && std::abs(p_m.y()) < w.goal_half_width_m) {
    const int goal = side > 0 ? 4 : 5;
    if (along(p_m, 0, side) < w.walls[goal].face_m + kBehindGoal_m) return goal;
  }
  return base;
}

void note_ball_seen(FieldWalls& w, const Eigen::Vector2d& p_m, double ball_radius_m) {
  if (!w.initialised) return;
  for (int axis = 0; axis < 2; ++axis) {
    const double side = p_m[axis] >= 0.0 ? 1.0 : -1.0;
    const int k = wall_ahead(w, p_m, axis, side);
    if (k < 0) continue;
    FieldWalls::Wall& wall = w.walls[k];
    const double c = along(p_m, axis, side);
    if (c + ball_radius_m > wall.published_face_m + kMaxWallOffset_m) continue;
    wall.farthest_m = std::max(wall.farthest_m, c);
    // The goals' depth is part of the rules and does not move; the side
    // walls' distance is the venue's (grSim's differs from its geometry).
    // A ball beyond a known wall shows it was learned wrong: unknown again,
    // until a ball comes back from where it stands.
    if (!wall.goal && wall.state != WallState::kUnknown && c + ball_radius_m > wall.face_m + kBeyondTolerance_m) {
      wall.state = WallState::kUnknown;
      wall.farthest_m = c;
    }
  }
}

namespace {

WallBounce make_bounce(const FieldWalls& w, int k, TimeS t_contact, const Eigen::Vector2d& p_contact,
                       const Eigen::Vector2d& v_in, const WallOptions& o) {
  const FieldWalls::Wall& wall = w.walls[k];
  WallBounce b;
  b.wall = k;
  b.t_contact_s = t_contact;
  b.p_contact_m = p_contact;
  b.v_in_m_s = v_in;
  b.normal = Eigen::Vector2d::Zero();
  b.normal[wall.axis] = -wall.side;
  b.normal_speed_m_s = -v_in.dot(b.normal);
  const Eigen::Vector2d v_t = v_in + b.normal_speed_m_s * b.normal;
  b.v_out_m_s = o.tangential_keep * v_t + o.restitution * b.normal_speed_m_s * b.normal;
  b.hop_vz_m_s = o.hop_per_speed * b.normal_speed_m_s;
  return b;
}

}  // namespace

std::optional<WallBounce> bounce_off_walls(const FieldWalls& w, const Eigen::Vector2d& p0_m,
                                           const Eigen::Vector2d& v0_m_s, TimeS t0, TimeS t1,
                                           double ball_radius_m, const WallOptions& o) {
  if (!o.enabled || !w.initialised || !(t1 > t0) || !p0_m.allFinite() || !v0_m_s.allFinite()) return std::nullopt;
  std::optional<WallBounce> first;
  for (int axis = 0; axis < 2; ++axis) {
    if (std::abs(v0_m_s[axis]) < o.min_normal_speed_m_s) continue;
    const double side = v0_m_s[axis] > 0.0 ? 1.0 : -1.0;
    const int k = wall_ahead(w, p0_m, axis, side);
    if (k < 0 || w.walls[k].state != WallState::kKnown) continue;
    const double limit = w.walls[k].face_m - ball_radius_m;
    const double c0 = along(p0_m, axis, side);
    // Already well past the face: a bad estimate, or the ball is behind the
    // wall (outside it, placed there); not a bounce.
    if (c0 > limit + kBeyondTolerance_m) continue;
    const double dt = std::max(0.0, (limit - c0) / (side * v0_m_s[axis]));
    if (t0 + dt > t1 || (first && t0 + dt >= first->t_contact_s)) continue;
    Eigen::Vector2d p_contact = p0_m + v0_m_s * dt;
    p_contact[axis] = side * limit;  // a ball estimated a little past it bounces from the face
    // A goal's back stops only what enters the goal.
    if (w.walls[k].goal && std::abs(p_contact.y()) >= w.goal_half_width_m) continue;
    first = make_bounce(w, k, t0 + dt, p_contact, v0_m_s, o);
  }
  return first;
}

std::optional<WallBounce> bounce_off_frontier(const FieldWalls& w, const Eigen::Vector2d& p_last_m,
                                              const Eigen::Vector2d& v_m_s, TimeS t_last,
                                              const Eigen::Vector2d& z_m, TimeS t, double ball_radius_m,
                                              const std::optional<Eigen::Vector3d>& camera_F_m,
                                              const WallOptions& o) {
  if (!o.enabled || !w.initialised || !(t > t_last) || !p_last_m.allFinite() || !v_m_s.allFinite() || !z_m.allFinite())
    return std::nullopt;
  for (int axis = 0; axis < 2; ++axis) {
    const double side = v_m_s[axis] >= 0.0 ? 1.0 : -1.0;
    const double vn = side * v_m_s[axis];
    if (vn < o.min_normal_speed_m_s) continue;
    const int k = wall_ahead(w, p_last_m, axis, side);
    if (k < 0 || w.walls[k].state == WallState::kKnown) continue;
    // A presumed wall stands where it is published; an unknown one at least
    // where the farthest ball was.
    const double frontier = w.walls[k].state == WallState::kPresumed ? w.walls[k].face_m - ball_radius_m
                                                                      : w.walls[k].farthest_m;
    const double c_last = along(p_last_m, axis, side);
    if (frontier - c_last > o.frontier_reach_m) continue;
    const double c_rolled = c_last + vn * (t - t_last);
    // It would have passed the frontier, and is seen short of where it
    // would be: something stopped it where balls stop.
    if (c_rolled <= frontier || c_rolled - along(z_m, axis, side) < o.min_shortfall_m) continue;
    // When it turned: it rolled out at vn, then back at restitution * vn
    // (hopping, if it was fast: seen from a camera inside the field, the
    // hop's ground projection lies further out by the height times the
    // camera's lever), to be seen at c_z at t. That place grows with the
    // turning time, so bisect. Not short of the frontier: a ball was there.
    const double e = o.restitution, g = kGravity_m_s2, T = t - t_last;
    const double vz = o.hop_per_speed * vn;
    double lever = 0.0;  // outward ground shift per metre of height
    if (camera_F_m && vz * vz / (2.0 * g) >= o.min_hop_height_m && camera_F_m->z() > 0.5)
      lever = std::max(0.0, c_last - along(camera_F_m->head<2>(), axis, side)) / camera_F_m->z();
    const double c_z = along(z_m, axis, side);
    auto seen_at = [&](double dt) {
      const double tau = T - dt;
      return c_last + vn * dt - e * vn * tau + lever * std::max(0.0, vz * tau - 0.5 * g * tau * tau);
    };
    double lo = std::max(0.0, (frontier - c_last) / vn), hi = T;
    if (lo >= hi) {
      lo = hi;
    } else {
      for (int i = 0; i < 30; ++i) {
        const double mid = 0.5 * (lo + hi);
        (seen_at(mid) < c_z ? lo : hi) = mid;
      }
    }
    const double dt = 0.5 * (lo + hi);
    return make_bounce(w, k, t_last + dt, p_last_m + v_m_s * dt, v_m_s, o);
  }
  return std::nullopt;
}

void confirm_wall(FieldWalls& w, int wall, const Eigen::Vector2d& p_contact_m, double ball_radius_m) {
  if (wall < 0 || wall >= static_cast<int>(w.walls.size())) return;
  FieldWalls::Wall& k = w.walls[wall];
  const double c = along(p_contact_m, k.axis, k.side);
  k.face_m = c + ball_radius_m;
  k.farthest_m = std::max(k.farthest_m, c);
  k.state = WallState::kKnown;
}

Eigen::Vector2d position_after(const WallBounce& b, TimeS t) {
  return b.p_contact_m + b.v_out_m_s * std::max(0.0, t - b.t_contact_s);
}

}  // namespace vigil
