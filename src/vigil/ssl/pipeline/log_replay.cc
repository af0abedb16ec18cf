#include "vigil/ssl/pipeline/log_replay.h"

namespace vigil {

LogReplayResult replay_log(const std::string& path, Tracker& tracker, const LogReplayCallbacks& cb) {
  log::LogReader reader(path);
  VisionDecoder decoder;
  TrackingSession session(tracker, cb.on_output ? cb.on_output : [](const OutputTag&, const WorldState&) {});
  LogReplayResult result;
  log::LogRecord rec;
  std::uint64_t frames = 0;
  while (reader.next(rec)) {
    ++result.records;
    if (cb.on_record) cb.on_record(rec);
    if (rec.type != static_cast<int>(log::MessageType::kVision2014) &&
        rec.type != static_cast<int>(log::MessageType::kVision2010))
      continue;
    if (!decoder.decode(rec.type, rec.payload, rec.receive_time_ns)) continue;
    if (decoder.has_geometry()) session.on_geometry(decoder.geometry());
    if (decoder.has_frame()) {
      const CameraFrame& f = decoder.frame();
      if (cb.on_frame) cb.on_frame(f);
      session.on_frame(f, OutputTag{frames++, f.camera_id, f.frame_number, f.t_capture_s, rec.receive_time_ns});
    }
  }
  session.finish();
  result.decode = decoder.counters();
  result.problem = reader.problem();
  return result;
}

VisionInputs load_vision_inputs(const std::string& path) {
  VisionInputs out;
  log::LogReader reader(path);
  VisionDecoder decoder;
  log::LogRecord rec;
  while (reader.next(rec)) {
    ++out.read.records;
    if (rec.type != static_cast<int>(log::MessageType::kVision2014) &&
        rec.type != static_cast<int>(log::MessageType::kVision2010))
      continue;
    if (!decoder.decode(rec.type, rec.payload, rec.receive_time_ns)) continue;
    VisionInput in;
    in.receive_time_ns = rec.receive_time_ns;
    if (decoder.has_geometry()) in.geometry = decoder.geometry();
    if (decoder.has_frame()) in.frame = decoder.frame();
    out.inputs.push_back(std::move(in));
  }
  out.read.decode = decoder.counters();
  out.read.problem = reader.problem();
  return out;
}

void run_inputs(const std::vector<VisionInput>& inputs, Tracker& tracker, const TrackingSession::Emit& on_output) {
  TrackingSession session(tracker, on_output);
  std::uint64_t frames = 0;
  for (const VisionInput& in : inputs) {
    if (in.geometry) session.on_geometry(*in.geometry);
    if (in.frame)
      session.on_frame(*in.frame, OutputTag{frames++, in.frame->camera_id, in.frame->frame_number,
                                            in.frame->t_capture_s, in.receive_time_ns});
  }
  session.finish();
}

}  // namespace vigil
