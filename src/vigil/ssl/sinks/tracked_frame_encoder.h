// WorldState -> TrackerWrapperPacket (the tracked-frame protocol that
// autorefs and AIs consume; SI units, see ssl-wire.md section 2).
#pragma once

#include "vigil/ssl/world/world_state.h"

#include "ssl_tracked.pb.h"

#include <cstdint>
#include <string>

namespace vigil {

struct TrackedFrameSource {
  std::string uuid;         // random, constant for one tracker instance
  std::string source_name = "vigil";
};

/// A random RFC 4122 version-4 uuid, from the OS's entropy (an edge
/// function: the estimation core never calls it).
std::string make_uuid();

/// Fills out (reusing its storage).
void encode_tracked_frame(const WorldState& world, std::uint32_t frame_number, const TrackedFrameSource& source,
                          vigil::tracked::TrackerWrapperPacket& out);

}  // namespace vigil
