// Chip kicks in the ball stage (ssl/world/ball_stage.h): detect that a ball left
// the floor, follow it in 3D while it flies and hops, hand it back to the
// rolling filter when it rolls.
//
// Within one tracker step, around the ball stage's own association:
//   predict_flight      moves every flying hypothesis to the step's instant
//                       (bounces included); one that has landed goes back to
//                       its rolling filter;
//   associate_flights   each flying hypothesis takes, from every camera, the
//                       sighting that best fits its ground projection in that
//                       camera (ssl/filters/ground_projection.h) and updates its
//                       chip filter; the joined observations it took are
//                       withheld from the rolling association;
//   watch_for_chip      a rolling hypothesis after a kick (or new, or just
//                       bounced off a robot) collects its cameras' sightings;
//                       once they fit a parabola far better than anything on
//                       the floor (ssl/filters/chip_fit.h), it flies.
#pragma once

#include "vigil/ssl/association/camera_registry.h"
#include "vigil/ssl/association/joiner.h"
#include "vigil/ssl/world/ball_robot_contact.h"
#include "vigil/ssl/world/ball_wall_contact.h"
#include "vigil/ssl/world/tracker_data.h"
#include "vigil/ssl/world/tracker_options.h"

#include <span>

namespace vigil {

struct ChipContext {
  const TrackerOptions& o;
  const CameraRegistry& cameras;
  const JoinedStep& step;
  TrackerData& d;
  std::span<const RobotBody> bodies;  // the robots at the step's instant
  /// Where detect_chip's recent answers are kept (nullptr: none kept).
  DetectChipMemo* detect_memo = nullptr;
};

/// The chip filter's options in use: the configured ones, with the
/// horizontal deceleration in flight and the process noise learned from
/// measured hops once there are chips.learn_flight_decel_after of them.
ChipFilterOptions flight_filter_options(const TrackerOptions& o, const TrackerData& d);

/// Step 1: predict a flying slot to the step's instant; hands it back to the
/// rolling filter when it has landed. Returns whether it still flies.
bool predict_flight(const ChipContext& c, BallSlot& slot);

/// Step 2: flying slots take their sightings. claimed[i] is set for every
/// joined observation i they used (it must not start a new hypothesis).
void associate_flights(const ChipContext& c, std::span<bool> claimed);

/// Starts (or restarts) collecting sightings for a chip test at t.
void start_chip_watch(const ChipContext& c, BallSlot& slot);

/// Step 3: slot (rolling) was updated with joined observation `observation`
/// this step: its sightings join the watch, and the chip test runs.
void watch_for_chip(const ChipContext& c, BallSlot& slot, int observation);

/// The primary was kicked at this step (its rolling filter restarted):
/// watch every camera's sightings in reach of the kick point for a chip.
void start_kick_watch(const ChipContext& c, const BallSlot& kicked);

/// Once per step, after the association: feeds the kick watch and, on a
/// chip, makes the kicked hypothesis fly. flight_claimed marks the joined
/// observations that flying balls took (not the kicked ball's).
void watch_kick(const ChipContext& c, std::span<const bool> flight_claimed);

/// The rolling slot bounced off a wall (ssl/world/ball_wall_contact.h) fast
/// enough to hop: it flies from the contact with the wall model's velocity
/// and its uncertainty as the prior, so that the first sightings already
/// land on the hop's ground projections. If observation >= 0, that joined
/// observation's sightings update the flight at once. Returns false (and
/// changes nothing) when the hop would be too low to follow.
bool hop_off_wall(const ChipContext& c, BallSlot& slot, const WallBounce& b, int observation);

/// Ground projections of a flying slot in each active camera; whether p is
/// within radius of any of them (a hypothesis started on another camera's
/// view of the same flying ball).
bool near_flight_projection(const ChipContext& c, const BallSlot& flying, const Eigen::Vector2d& p_F_m,
                            double radius_m);

}  // namespace vigil
