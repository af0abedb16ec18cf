// Drives a Tracker from decoded vision input and hands out one world state
// per detection packet, at that packet's t_capture, once the tracker has
// processed the instant the packet belongs to. This is what `vigil replay`,
// `vigil eval` and the experiments share; `vigil serve` drives the tracker
// itself, at a fixed rate.
#pragma once

#include "vigil/ssl/world/tracker.h"

#include <cstdint>
#include <deque>
#include <functional>

namespace vigil {

/// Which input packet an output belongs to.
struct OutputTag {
  std::uint64_t input_index = 0;  // caller's numbering of the input packet
  int camera_id = 0;
  std::uint32_t frame_number = 0;
  TimeS t_capture_s = 0.0;
  TimeNs receive_time_ns = 0;
};

class TrackingSession {
 public:
  using Emit = std::function<void(const OutputTag&, const WorldState&)>;

  TrackingSession(Tracker& tracker, Emit emit) : tracker_(tracker), emit_(std::move(emit)) {}

  void on_geometry(const FieldGeometry& g) { tracker_.set_geometry(g); }
  void on_frame(const CameraFrame& frame, const OutputTag& tag);
  /// Processes what is still pending and emits the remaining outputs.
  void finish();

 private:
  void emit_ready();

  Tracker& tracker_;
  Emit emit_;
  std::deque<OutputTag> waiting_;
  WorldState state_;
};

}  // namespace vigil
