// The whole offline path of `vigil replay`: read a vision log, decode and
// sanitise each packet, track, encode one tracked frame per detection
// packet, and write the input records and the tracked frames to a new log
// (and, optionally, CSV tracks). The command and the benchmark of the whole
// path both call this, so the benchmark measures what a user runs.
#pragma once

#include "vigil/ssl/pipeline/log_replay.h"
#include "vigil/ssl/sinks/tracked_frame_encoder.h"
#include "vigil/ssl/sinks/tracks_csv.h"

#include <cstdint>
#include <string>

namespace vigil {

struct ReplayToLogResult {
  LogReplayResult read;
  std::uint32_t tracked_frames = 0;
};

/// Replays in_path through tracker into out_path (input records, without
/// their index, and after each detection packet a TrackerWrapperPacket
/// stamped with its capture time). csv may be null. Throws what
/// replay_log and the log writer throw (unreadable input, unwritable
/// output).
ReplayToLogResult replay_to_log(const std::string& in_path, const std::string& out_path, Tracker& tracker,
                                const TrackedFrameSource& source, TracksCsvWriter* csv);

}  // namespace vigil
