// How a ball and the field's boundary walls interact, for the predictor and
// the chip stage:
//  - a ball that rolls into a wall comes back with `restitution` of its
//    speed along the wall's normal and `tangential_keep` of its speed along
//    the wall;
//  - a fast one climbs the wall and hops back through the air, leaving it
//    with an upward speed of hop_per_speed times the normal speed it came
//    in with. From one camera's ground projections such a hop looks like a
//    ball that speeds up towards the camera, then stops dead: the rolling
//    filter follows the projection, 4-5 cm off the ball for the 0.2 s of a
//    hop off a 3.4 m/s pass.
// (The six wall hits of the shared grSim captures: restitution 0.49-0.50,
// tangential keep 0.44-0.70, hop 0.20-0.27 of the normal speed.)
//
// Where the walls stand: a wall is *presumed* at the published place (the
// field plus boundary_width; a goal's back at goal_depth behind its goal
// line) until a ball is seen beyond it. grSim's end walls stand at 6.6 m on
// a 12 m field with a 0.3 m boundary, so that happens. Such a wall is then
// *unknown*: it stands at least as far out as the farthest ball seen there,
// and nothing is predicted to bounce off it, until a ball is seen to come
// back from that frontier: the wall is *known* there. Geometry only: this
// reads no clock; times are the caller's.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/measurements/field_geometry.h"

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <optional>

namespace vigil {

struct WallOptions {
  bool enabled = true;
  double restitution = 0.5;        // normal speed kept
  double tangential_keep = 0.6;    // speed along the wall kept
  double hop_per_speed = 0.25;     // upward speed leaving the wall, per m/s of normal speed
  /// How far off these may be, 1-sigma, as fractions of the normal speed
  /// (tangential: of the tangential speed): the hop's prior covariance.
  double restitution_sigma = 0.1;
  double tangential_keep_sigma = 0.2;
  double hop_sigma = 0.1;
  /// A bounce is followed as a hop in the air when its apex would be at
  /// least this high (lower hops look like rolling to vision).
  double min_hop_height_m = 0.01;
  /// A rolling ball coming back from an unknown wall's frontier: it moved
  /// outwards at least this fast before, and is seen at least this much
  /// short of where it would have rolled.
  double min_normal_speed_m_s = 0.3;
  double min_shortfall_m = 0.02;
  /// ...and it was last seen within this of the frontier.
  double frontier_reach_m = 0.15;
  /// Slower than min_normal_speed_m_s into a wall, a ball is not predicted
  /// to bounce: a ball rolling along a wall or resting against it would
  /// otherwise "bounce" on its velocity's noise.
};

enum class WallState : unsigned char { kPresumed, kUnknown, kKnown };

/// The six straight walls that stop a ball on an SSL field: the four sides
/// and the backs of the two goals. Each is a plane |coordinate| = face_m
/// along one axis (0: x, 1: y) on one side (+1, -1); a goal's back applies
/// to balls within the goal's width.
struct FieldWalls {
  struct Wall {
    int axis = 0;
    double side = 1.0;
    bool goal = false;
    double face_m = 0.0;         // where the wall's face stands (its coordinate's magnitude)
    double published_face_m = 0.0;  // where the geometry puts it
    double farthest_m = 0.0;     // the farthest ball centre seen towards it
    WallState state = WallState::kPresumed;
  };
  std::array<Wall, 6> walls{};
  double half_length_m = 6.0;
  double half_width_m = 4.5;  // the field lines (the walls stand a boundary beyond)
  double goal_half_width_m = 0.9;
  bool initialised = false;
};

/// Walls where the geometry puts them; what earlier balls showed (known and
/// unknown walls, frontiers) is kept from `learned` when it is initialised.
FieldWalls walls_from_geometry(const FieldGeometry& g, const FieldWalls& learned);

/// The primary ball, rolling, seen (filtered) at p: a presumed or known
/// wall it is beyond becomes unknown; frontiers move out to it. A ball more
/// than kMaxWallOffset_m beyond where the geometry puts a wall is outside
/// it (flew over it, or was carried) and says nothing of it.
void note_ball_seen(FieldWalls& w, const Eigen::Vector2d& p_m, double ball_radius_m);

/// Whether p lies inside the field lines by at least margin_m (false for
/// walls never set; a Tracker starts from the default geometry's, Division
/// A, until the vision sends its own).
inline bool inside_field_lines(const FieldWalls& w, const Eigen::Vector2d& p_m, double margin_m) {
  return w.initialised && std::abs(p_m.x()) <= w.half_length_m - margin_m &&
         std::abs(p_m.y()) <= w.half_width_m - margin_m;
}

/// Which wall stops a ball at p moving along axis `axis` towards `side`
/// (a goal's back within the goal's width, else the side wall), or -1.
int wall_ahead(const FieldWalls& w, const Eigen::Vector2d& p_m, int axis, double side);

struct WallBounce {
  int wall = -1;
  TimeS t_contact_s = 0.0;
  Eigen::Vector2d p_contact_m = Eigen::Vector2d::Zero();  // ball centre at contact
  Eigen::Vector2d v_in_m_s = Eigen::Vector2d::Zero();
  Eigen::Vector2d v_out_m_s = Eigen::Vector2d::Zero();  // after the bounce (the model's)
  Eigen::Vector2d normal = Eigen::Vector2d::Zero();     // the wall's, pointing into the field
  double normal_speed_m_s = 0.0;                        // speed into the wall before, > 0
  double hop_vz_m_s = 0.0;                              // the model's upward speed leaving it
};

/// The bounce of a ball at p0 (time t0) moving straight at v0 until t1 off a
/// known wall, if it reaches one in (t0, t1]. (A presumed wall may stand
/// elsewhere, grSim's do: a ball is only predicted to bounce off a wall
/// that some ball was seen to bounce off.)
std::optional<WallBounce> bounce_off_walls(const FieldWalls& w, const Eigen::Vector2d& p0_m,
                                           const Eigen::Vector2d& v0_m_s, TimeS t0, TimeS t1,
                                           double ball_radius_m, const WallOptions& o);

/// A ball last seen at p_last (t_last) moving at v towards a wall not yet
/// known is seen at z at t, short of where it would have rolled: it came
/// back from the wall, which stands at the frontier (the farthest place a
/// ball reached towards an unknown wall; a presumed wall's own place).
/// The contact is when the ball, rolling out and coming back by the
/// model, is seen at z; camera_F_m, the centre of the camera that saw it,
/// lets a fast ball's hop be allowed for (its ground projection lies
/// outward of the ball). Returns that bounce (the
/// contact where the ball would have reached the frontier).
std::optional<WallBounce> bounce_off_frontier(const FieldWalls& w, const Eigen::Vector2d& p_last_m,
                                              const Eigen::Vector2d& v_m_s, TimeS t_last,
                                              const Eigen::Vector2d& z_m, TimeS t, double ball_radius_m,
                                              const std::optional<Eigen::Vector3d>& camera_F_m,
                                              const WallOptions& o);

/// A bounce was seen off wall `wall` with the ball centre at contact p: the
/// wall is known there.
void confirm_wall(FieldWalls& w, int wall, const Eigen::Vector2d& p_contact_m, double ball_radius_m);

/// The position and velocity of a ball that bounced (rolling) at t.
Eigen::Vector2d position_after(const WallBounce& b, TimeS t);

}  // namespace vigil
