// Tracked frames from any tracker (vigil's, the autoreferees', a team's):
// a TrackerWrapperPacket decoded into the WorldState that vigil's own sinks
// and the live view take. Covariances are not on the wire: they stay zero.
// Non-finite numbers and robots without an id or a team are dropped and
// counted; the packet's other contents are kept.
#pragma once

#include "vigil/ssl/world/world_state.h"

#include <cstdint>
#include <string>
#include <string_view>

namespace vigil {

struct TrackedFrameCounters {
  std::uint64_t packets = 0;
  std::uint64_t undecodable = 0;  // not a TrackerWrapperPacket, or no tracked frame in it
  std::uint64_t dropped = 0;      // balls or robots with non-finite numbers or no identity
};

struct DecodedTrackedFrame {
  WorldState world;
  std::string uuid, source_name;
  std::uint32_t frame_number = 0;
};

/// Decodes bytes into out. Returns false (and counts) when they are not a
/// tracked frame.
bool decode_tracked_frame(std::string_view bytes, DecodedTrackedFrame& out, TrackedFrameCounters& counters);

}  // namespace vigil
