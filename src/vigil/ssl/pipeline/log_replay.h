// Runs the tracker over a vision log: streaming (any size), or over inputs
// loaded once into memory (for experiments that replay one capture many
// times with changes).
#pragma once

#include "vigil/ssl/pipeline/tracking_session.h"
#include "vigil/ssl/pipeline/vision_decoder.h"
#include "vigil/ssl/sources/log/log_reader.h"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace vigil {

struct LogReplayCallbacks {
  std::function<void(const log::LogRecord&)> on_record;  // every input record, in order
  std::function<void(const CameraFrame&)> on_frame;      // every decoded detection frame
  TrackingSession::Emit on_output;                       // one per detection frame
};

struct LogReplayResult {
  std::uint64_t records = 0;
  VisionDecodeCounters decode;
  std::optional<log::LogProblem> problem;  // the log's first read problem
};

/// Streams the log at path through tracker. Throws only when the file cannot
/// be opened or is not an SSL log; a truncated file replays its good part and
/// reports the problem.
LogReplayResult replay_log(const std::string& path, Tracker& tracker, const LogReplayCallbacks& callbacks);

/// A vision log decoded into memory.
struct VisionInput {
  TimeNs receive_time_ns = 0;
  std::optional<FieldGeometry> geometry;
  std::optional<CameraFrame> frame;
};
struct VisionInputs {
  std::vector<VisionInput> inputs;
  LogReplayResult read;
};
VisionInputs load_vision_inputs(const std::string& path);

/// Runs tracker over inputs; emits one output per frame.
void run_inputs(const std::vector<VisionInput>& inputs, Tracker& tracker, const TrackingSession::Emit& on_output);

}  // namespace vigil
