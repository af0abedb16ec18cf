#include "vigil/ssl/pipeline/replay_to_log.h"

#include "vigil/ssl/sources/log/log_writer.h"

namespace vigil {

ReplayToLogResult replay_to_log(const std::string& in_path, const std::string& out_path, Tracker& tracker,
                                const TrackedFrameSource& source, TracksCsvWriter* csv) {
  log::LogWriter writer(out_path);
  vigil::tracked::TrackerWrapperPacket packet;
  std::string bytes;
  ReplayToLogResult result;

  LogReplayCallbacks cb;
  cb.on_record = [&](const log::LogRecord& r) {
    // The input's index points into the input; the writer makes its own.
    if (r.type != static_cast<int>(log::MessageType::kIndex2021)) writer.write(r.receive_time_ns, r.type, r.payload);
  };
  cb.on_output = [&](const OutputTag& tag, const WorldState& w) {
    encode_tracked_frame(w, result.tracked_frames, source, packet);
    packet.SerializeToString(&bytes);
    writer.write(tag.receive_time_ns, log::MessageType::kTracker2020, bytes);
    if (csv != nullptr) csv->write(result.tracked_frames, tag.camera_id, tag.frame_number, w);
    ++result.tracked_frames;
  };
  result.read = replay_log(in_path, tracker, cb);
  writer.close();
  return result;
}

}  // namespace vigil
