// Stage "robots" of one tracker step: predict every robot track to the
// step's instant, update it with its joined detection, start and end tracks.
// Robots are identified by (team, id), so association is by id, with a
// distance check that treats a jump as a new robot.
#pragma once

#include "vigil/ssl/association/camera_registry.h"
#include "vigil/ssl/association/joiner.h"
#include "vigil/ssl/world/tracker_data.h"

#include <vector>

namespace vigil {

void track_robots(const TrackerOptions& o, const CameraRegistry& cameras, const JoinedStep& step,
                  TrackerData& d);

/// The robots as rigid bodies at time t (for the ball's contact model).
/// Appends to out the bodies of active tracks, and their track indices.
void robot_bodies_at(const TrackerData& d, TimeS t, std::vector<RobotBody>& out, std::vector<int>* indices);

}  // namespace vigil
