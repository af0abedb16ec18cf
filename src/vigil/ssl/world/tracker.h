// The SSL tracker: camera frames in, the world's state at any instant out.
//
// Data flow (docs/architecture.md): CameraFrame -> camera registry and joiner
// (frames of one instant become one JoinedStep) -> robot stage -> ball stage
// (hypotheses, filters, contact, kicks, selector) -> WorldState.
//
// Time is explicit. Every frame carries its t_capture; the tracker never
// reads a clock. Frames of one instant from several cameras are grouped
// (a group is processed as soon as every active camera has reported, or
// when a later instant starts, or on flush()). A frame older than the newest
// processed instant is folded in exactly: the tracker keeps snapshots of its
// data before each step of the last history_s seconds, rewinds to the
// snapshot before the late frame, and re-runs the steps after it.
//
// Bad input is counted, never fatal: NaN or off-field detections, duplicate
// packets (two senders), frames older than the history, time jumps (reset).
#pragma once

#include "vigil/ssl/association/camera_registry.h"
#include "vigil/ssl/association/joiner.h"
#include "vigil/ssl/measurements/camera_frame.h"
#include "vigil/ssl/measurements/field_geometry.h"
#include "vigil/ssl/world/ball_stage.h"
#include "vigil/ssl/world/tracker_data.h"
#include "vigil/ssl/world/tracker_options.h"
#include "vigil/ssl/world/world_state.h"

#include <array>
#include <vector>

namespace vigil {

class Tracker {
 public:
  /// Throws std::invalid_argument with TrackerOptions::IsValid's message.
  explicit Tracker(TrackerOptions options = {});

  /// Geometry from vision: camera centres and, unless learning has replaced
  /// them, the ball model.
  void set_geometry(const FieldGeometry& geometry);

  /// Ingests one camera frame.
  void add_frame(const CameraFrame& frame);

  /// Processes frames still waiting for the other cameras of their instant.
  void flush();

  bool has_pending() const { return n_pending_ > 0; }
  TimeS pending_time_s() const { return pending_t_s_; }

  /// The world predicted to t, without changing the tracker. A t older than
  /// the newest processed instant returns that instant's estimate (the
  /// filters do not run backwards).
  WorldState state_at(TimeS t) const;
  void state_at(TimeS t, WorldState& out) const;  // reuses out's buffers

  TimeS time() const { return data_.t_s; }
  const TrackerCounters& counters() const { return data_.counters; }
  const CameraRegistry& cameras() const { return cameras_; }
  const TrackerData& data() const { return data_; }
  const TrackerOptions& options() const { return options_; }
  /// The field as the last geometry packet gave it (defaults before one).
  const FieldGeometry& geometry() const { return geometry_; }
  /// The ball model in use (published, then learned).
  const BallModelStraightTwoPhase& ball_model() const { return data_.ball_model; }

 private:
  struct HistoryEntry {
    /// The data before this step: kept every kSnapshotEvery steps only (a
    /// checkpoint). A late frame rewinds to the checkpoint before it and
    /// re-runs the steps from there; copying the whole data every step
    /// cost more than the step itself.
    bool has_before = false;
    TrackerData before;
    JoinedStep step;
    std::vector<CameraFrame> frames;  // the instant's raw frames, to re-join a late one
    std::vector<int> slots;
  };

  /// The history's i-th entry from its oldest.
  HistoryEntry& history_entry(std::size_t i);
  /// A free slot for one more entry: the ring grows when every slot is live.
  void make_history_room();
  bool sanitize(const CameraFrame& in, CameraFrame& out);
  bool is_duplicate(int slot, const CameraFrame& f);
  void process_pending();
  /// Joins frames of one instant and runs the step, in order or late.
  void process_frames(std::span<const SlottedFrame> frames, TimeS t);
  void record_and_run(std::span<const SlottedFrame> frames, const JoinedStep& step);
  void insert_late(std::span<const SlottedFrame> frames, TimeS t);
  void rerun_from(std::size_t k);
  void run_step(const JoinedStep& step);      // the stages
  void reset();  // after a time jump: forget the tracks, keep what was learnt

  TrackerOptions options_;
  FieldGeometry geometry_;
  bool geometry_set_ = false;
  CameraRegistry cameras_;
  TrackerData data_;
  BallStageScratch scratch_;

  std::vector<CameraFrame> pending_;  // reused buffers
  std::vector<int> pending_slots_;
  std::size_t n_pending_ = 0;
  TimeS pending_t_s_ = 0.0;
  JoinedStep joined_;
  std::vector<SlottedFrame> slotted_;
  CameraFrame sanitized_;

  std::vector<HistoryEntry> history_;  // ring, oldest at history_head_
  std::size_t history_head_ = 0, history_size_ = 0;
  std::size_t history_capacity_ = 0;  // most slots the ring grows to; 0: no history (history_s = 0)
  static constexpr int kSnapshotEvery = 4;
  int steps_since_snapshot_ = kSnapshotEvery;
  bool history_evicted_ = false;  // false: the history reaches back to the first step

  struct SeenFrame {
    std::uint32_t frame_number = 0;
    TimeS t_s = 0.0;
  };
  std::array<std::array<SeenFrame, 4>, kMaxCameras> recent_frames_{};
  std::array<int, kMaxCameras> recent_next_{};
};

}  // namespace vigil
