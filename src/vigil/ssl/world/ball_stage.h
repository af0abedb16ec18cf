// Stage "balls" of one tracker step: the ball hypotheses of paper 001
// (section 4.2) with a Kalman filter in every slot, the predictor's contact
// model, kick detection and the primary-ball selector.
//
// In order, for a step at instant t:
//  1. predict   every hypothesis to t: the two-phase rolling model, moved
//               with its robot when dribbled, bounced off robots it runs into;
//  2. associate joined ball observations with hypotheses: chi-squared gate
//               on the innovation; outside the gate but within physical reach
//               (max ball speed times the time unseen) means kicked or bounced;
//  3. update    gated pairs; restart the velocity of kicked ones;
//  4. spawn     new hypotheses for observations nobody claimed;
//  5. score     seen: rise; expected but missed: fall (slower when a robot
//               hides it); zero, or unseen too long: the hypothesis dies;
//  6. merge     hypotheses that became one ball;
//  7. select    the primary ball, with hysteresis so that a short burst of
//               false balls never takes over while the real one is seen.
#pragma once

#include "vigil/ssl/association/camera_registry.h"
#include "vigil/ssl/association/joiner.h"
#include "vigil/ssl/world/ball_robot_contact.h"
#include "vigil/ssl/world/tracker_data.h"

#include <vector>

namespace vigil {

/// Reused buffers, so the step does not allocate once warm.
struct BallStageScratch {
  std::vector<RobotBody> bodies;
  std::vector<int> body_track;  // robot track index of each body
  DetectChipMemo detect_memo;   // chip decisions of the last few steps
};

void track_balls(const TrackerOptions& o, const CameraRegistry& cameras, const JoinedStep& step,
                 TrackerData& d, BallStageScratch& scratch);

}  // namespace vigil
