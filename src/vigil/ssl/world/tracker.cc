#include "vigil/ssl/world/tracker.h"

#include "vigil/ssl/world/chip_stage.h"
#include "vigil/ssl/world/robot_stage.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace vigil {
namespace {

// Anything further out than this is not on any SSL field (Division A with
// margins is 13.4 x 10.4 m).
constexpr double kMaxAbsCoordinate_m = 20.0;
constexpr std::size_t kHistoryCapacity = 256;

bool finite_xy(const Eigen::Vector2d& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::abs(p.x()) < kMaxAbsCoordinate_m &&
         std::abs(p.y()) < kMaxAbsCoordinate_m;
}

}  // namespace

Tracker::Tracker(TrackerOptions options) : options_(options), cameras_(options.cameras) {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument(error);
  data_.ball_model = geometry_.straight;
  data_.chip_model = geometry_.chip;
  data_.walls = walls_from_geometry(geometry_, data_.walls);
  // The ring grows to what the history window holds (make_history_room),
  // at most this many steps: the steps of history_s, not 256 snapshots,
  // are built and touched.
  history_capacity_ = options_.history_s > 0 ? kHistoryCapacity : 0;
  history_.reserve(history_capacity_);
}

Tracker::HistoryEntry& Tracker::history_entry(std::size_t i) {
  return history_[(history_head_ + i) % history_.size()];
}

void Tracker::make_history_room() {
  if (history_size_ < history_.size() || history_.size() >= history_capacity_) return;
  // Every slot is live: unroll the ring so the oldest is first, and add one.
  std::rotate(history_.begin(), history_.begin() + static_cast<std::ptrdiff_t>(history_head_), history_.end());
  history_head_ = 0;
  history_.emplace_back();
}

void Tracker::set_geometry(const FieldGeometry& geometry) {
  geometry_ = geometry;
  geometry_set_ = true;
  cameras_.set_calibration(geometry);
  data_.walls = walls_from_geometry(geometry, data_.walls);
  // Published parameters stand until the ball has shown what it really does.
  const double learned_roll = data_.ball_model.acc_roll_m_s2;
  data_.ball_model = geometry.straight;
  // Learned bounce damping stands too (chip_stage.cc, measure_bounce).
  const ChipDampingEstimate& e = data_.chip_damping;
  const int n = options_.chips.learn_damping_after;
  const BallModelChipFixedLoss learned = data_.chip_model;
  data_.chip_model = geometry.chip;
  if (n > 0 && e.z_n >= n) data_.chip_model.damping_z = learned.damping_z;
  if (n > 0 && e.xy_first_n >= n) data_.chip_model.damping_xy_first_hop = learned.damping_xy_first_hop;
  if (n > 0 && e.xy_other_n >= n) data_.chip_model.damping_xy_other_hops = learned.damping_xy_other_hops;
  if (options_.learn_deceleration && data_.deceleration.ready(options_.deceleration))
    data_.ball_model.acc_roll_m_s2 = learned_roll;
  if (options_.chips.learn_slide_after > 0 && data_.slide.kicks() >= options_.chips.learn_slide_after)
    data_.ball_model.acc_slide_m_s2 = data_.slide.acc_slide_m_s2();
}

bool Tracker::sanitize(const CameraFrame& in, CameraFrame& out) {
  if (!std::isfinite(in.t_capture_s)) {
    ++data_.counters.invalid_detections;
    return false;
  }
  out.camera_id = in.camera_id;
  out.frame_number = in.frame_number;
  out.t_capture_s = in.t_capture_s;
  out.t_sent_s = in.t_sent_s;
  out.t_receive_s = in.t_receive_s;
  out.balls.clear();
  out.robots.clear();
  for (const BallDetection& b : in.balls) {
    if (finite_xy(b.p_F_m)) out.balls.push_back(b);
    else ++data_.counters.invalid_detections;
  }
  for (const RobotDetection& r : in.robots) {
    const bool ok = finite_xy(r.p_F_m) && r.id >= 0 && r.id < kMaxRobotId &&
                    (std::isnan(r.orientation_rad) || std::isfinite(r.orientation_rad));
    if (ok) out.robots.push_back(r);
    else ++data_.counters.invalid_detections;
  }
  return true;
}

bool Tracker::is_duplicate(int slot, const CameraFrame& f) {
  for (const SeenFrame& s : recent_frames_[slot])
    if (s.frame_number == f.frame_number && s.t_s == f.t_capture_s) return true;
  recent_frames_[slot][recent_next_[slot]] = SeenFrame{f.frame_number, f.t_capture_s};
  recent_next_[slot] = (recent_next_[slot] + 1) % static_cast<int>(recent_frames_[slot].size());
  return false;
}

void Tracker::reset() {
  ++data_.counters.time_jump_resets;
  TrackerData fresh;
  fresh.counters = data_.counters;
  fresh.ball_model = data_.ball_model;
  fresh.chip_model = data_.chip_model;
  fresh.chip_damping = data_.chip_damping;
  fresh.slide = data_.slide;
  fresh.deceleration = data_.deceleration;  // the floor did not change
  fresh.walls = data_.walls;                // nor the walls
  fresh.next_ball_track_id = data_.next_ball_track_id;
  data_ = fresh;
  history_size_ = 0;
  history_evicted_ = false;
  n_pending_ = 0;
  cameras_ = CameraRegistry(options_.cameras);
  if (geometry_set_) cameras_.set_calibration(geometry_);
  recent_frames_ = {};
}

void Tracker::add_frame(const CameraFrame& frame) {
  if (!sanitize(frame, sanitized_)) return;
  const CameraFrame& f = sanitized_;
  const TimeS newest = std::max(data_.t_s, n_pending_ ? pending_t_s_ : data_.t_s);
  if (std::isfinite(newest) && std::abs(f.t_capture_s - newest) > options_.max_time_jump_s) reset();

  const int slot = cameras_.slot_of(f.camera_id);
  if (slot < 0) {
    ++data_.counters.unknown_camera_frames;
    return;
  }
  if (is_duplicate(slot, f)) {
    ++data_.counters.duplicate_frames;
    return;
  }
  ++data_.counters.frames;
  cameras_.observe(slot, f);

  const double tol = options_.same_instant_tolerance_s;
  if (n_pending_ > 0 && f.t_capture_s > pending_t_s_ + tol) process_pending();
  if (n_pending_ > 0 && f.t_capture_s < pending_t_s_ - tol) {
    // Older than the group being collected: an instant of its own (or one
    // already processed, which it joins).
    const SlottedFrame sf{&f, slot};
    process_frames(std::span<const SlottedFrame>(&sf, 1), f.t_capture_s);
    return;
  }
  if (n_pending_ == 0) pending_t_s_ = f.t_capture_s;
  if (pending_.size() <= n_pending_) {
    pending_.emplace_back();
    pending_slots_.emplace_back();
  }
  pending_[n_pending_] = f;  // copy-assign reuses the vectors' capacity
  pending_slots_[n_pending_] = slot;
  ++n_pending_;

  std::uint32_t have = 0;
  for (std::size_t i = 0; i < n_pending_; ++i) have |= 1u << pending_slots_[i];
  const std::uint32_t active = cameras_.active_mask(f.t_capture_s);
  if ((have & active) == active) process_pending();
}

void Tracker::flush() {
  if (n_pending_ > 0) process_pending();
}

void Tracker::process_pending() {
  slotted_.clear();
  for (std::size_t i = 0; i < n_pending_; ++i) slotted_.push_back(SlottedFrame{&pending_[i], pending_slots_[i]});
  n_pending_ = 0;
  process_frames(slotted_, pending_t_s_);
}

void Tracker::process_frames(std::span<const SlottedFrame> frames, TimeS t) {
  const double tol = options_.same_instant_tolerance_s;
  if (t <= data_.t_s + tol && data_.counters.steps > 0) {
    insert_late(frames, t);
    return;
  }
  join_frames(frames, cameras_, options_.joiner, joined_);
  record_and_run(frames, joined_);
}

void Tracker::record_and_run(std::span<const SlottedFrame> frames, const JoinedStep& step) {
  if (history_capacity_ > 0) {
    // Forget what is older than the history window, then remember this step.
    while (history_size_ > 0 &&
           (history_size_ == history_capacity_ || step.t_s - history_entry(0).step.t_s > options_.history_s)) {
      history_head_ = (history_head_ + 1) % history_.size();
      --history_size_;
      history_evicted_ = true;
    }
    make_history_room();
    HistoryEntry& e = history_entry(history_size_);
    e.has_before = history_size_ == 0 || ++steps_since_snapshot_ >= kSnapshotEvery;
    if (e.has_before) {
      e.before = data_;
      steps_since_snapshot_ = 0;
    }
    e.step = step;
    e.frames.resize(frames.size());
    e.slots.resize(frames.size());
    for (std::size_t i = 0; i < frames.size(); ++i) {
      e.frames[i] = *frames[i].frame;
      e.slots[i] = frames[i].slot;
    }
    ++history_size_;
  }
  run_step(step);
}

void Tracker::insert_late(std::span<const SlottedFrame> frames, TimeS t) {
  const double tol = options_.same_instant_tolerance_s;
  const std::size_t n = history_capacity_;
  auto entry = [&](std::size_t i) -> HistoryEntry& { return history_entry(i); };
  if (history_size_ == 0 || (history_evicted_ && t < entry(0).step.t_s - tol)) {
    ++data_.counters.late_frames_dropped;
    return;
  }
  // The first entry of this instant or later.
  std::size_t k = 0;
  while (k < history_size_ && entry(k).step.t_s < t - tol) ++k;
  // A checkpoint at or before index i to re-run from.
  auto checkpoint_at_or_before = [&](std::size_t i) {
    for (std::size_t j = 0; j <= i && j < history_size_; ++j)
      if (entry(i - j).has_before) return true;
    return false;
  };

  if (k < history_size_ && std::abs(entry(k).step.t_s - t) <= tol) {
    // The instant was processed without this frame: re-join it with the others.
    if (!checkpoint_at_or_before(k)) {
      ++data_.counters.late_frames_dropped;  // older than the oldest checkpoint
      return;
    }
    ++data_.counters.late_frames_folded_in;
    HistoryEntry& e = entry(k);
    for (const SlottedFrame& sf : frames) {
      e.frames.push_back(*sf.frame);
      e.slots.push_back(sf.slot);
    }
  } else {
    // A new instant between k-1 and k: make room (dropping the oldest if full).
    if (history_size_ == n) {
      history_head_ = (history_head_ + 1) % history_.size();
      --history_size_;
      history_evicted_ = true;
      if (k == 0) {
        ++data_.counters.late_frames_dropped;
        return;
      }
      --k;
    }
    // Nothing ran between the new instant and the step after it: that
    // step's checkpoint, if it has one, is the new instant's too.
    const bool copy_next = k < history_size_ && entry(k).has_before;
    if (!copy_next && (k == 0 || !checkpoint_at_or_before(k - 1))) {
      ++data_.counters.late_frames_dropped;  // older than the oldest checkpoint
      return;
    }
    ++data_.counters.late_frames_folded_in;
    make_history_room();
    for (std::size_t i = history_size_; i > k; --i) std::swap(entry(i), entry(i - 1));
    ++history_size_;
    HistoryEntry& e = entry(k);
    e.has_before = copy_next;
    if (copy_next) e.before = entry(k + 1).before;
    e.step.t_s = t;
    e.frames.clear();
    e.slots.clear();
    for (const SlottedFrame& sf : frames) {
      e.frames.push_back(*sf.frame);
      e.slots.push_back(sf.slot);
    }
    ++data_.counters.steps;  // a new instant (re-runs of old ones are not counted)
  }
  while (!entry(k).has_before) --k;  // back to the checkpoint (one exists, checked above)
  rerun_from(k);
}

void Tracker::rerun_from(std::size_t k) {
  const TrackerCounters counters = data_.counters;  // counters describe the input: not rewound
  data_ = history_entry(k).before;
  for (std::size_t i = k; i < history_size_; ++i) {
    HistoryEntry& e = history_entry(i);
    if (e.has_before) e.before = data_;
    slotted_.clear();
    for (std::size_t j = 0; j < e.frames.size(); ++j) slotted_.push_back(SlottedFrame{&e.frames[j], e.slots[j]});
    join_frames(slotted_, cameras_, options_.joiner, e.step);
    run_step(e.step);
  }
  data_.counters = counters;
}

void Tracker::run_step(const JoinedStep& step) {
  track_robots(options_, cameras_, step, data_);
  track_balls(options_, cameras_, step, data_, scratch_);
  data_.t_s = std::max(data_.t_s, step.t_s);
  ++data_.counters.steps;
}

WorldState Tracker::state_at(TimeS t) const {
  WorldState out;
  state_at(t, out);
  return out;
}

void Tracker::state_at(TimeS t, WorldState& out) const {
  out.t_s = t;
  out.balls.clear();
  out.robots.clear();
  out.kick = data_.kick;

  // Robots first: a dribbled ball moves with its robot.
  for (int k = 0; k < kMaxRobotTracks; ++k) {
    const RobotTrack& r = data_.robots[k];
    if (!r.active) continue;
    const RobotFilter::Vec6 x = r.filter.peek(t);
    RobotEstimate e;
    e.team = static_cast<Team>(k / kMaxRobotId);
    e.id = k % kMaxRobotId;
    e.p_F_m = x.head<2>();
    e.orientation_rad = x(2);
    e.v_F_m_s = x.segment<2>(3);
    e.omega_rad_s = x(5);
    e.pose_covariance = r.filter.pose_covariance_at(t, options_.robot_filter);
    e.visibility = r.t_last_seen_s >= data_.t_s ? r.visibility : 0.0;
    out.robots.push_back(e);
  }

  auto emit_ball = [&](const BallSlot& s) {
    BallEstimate b;
    b.track_id = s.track_id;
    if (s.flight.active) {  // in the air: 3D from the chip filter
      const ChipFilter::Vec6 x6 = s.flight.filter.peek(t, data_.chip_model, flight_filter_options(options_, data_));
      b.p_F_m = x6.head<3>();
      b.v_F_m_s = x6.tail<3>();
      b.covariance = s.flight.filter.planar_covariance();  // the covariance at the last step, as for rolling balls
      const double unseen = t - s.t_last_seen_s;
      b.visibility = s.visibility * (unseen <= 0.02 ? 1.0 : std::exp(-(unseen - 0.02) / 0.2));
      b.score = s.score;
      out.balls.push_back(b);
      return;
    }
    BallFilter::Vec4 x = s.filter.peek(t, data_.ball_model);
    if (s.dribbler_robot >= 0 && data_.robots[s.dribbler_robot].active) {
      const RobotFilter::Vec6 r = data_.robots[s.dribbler_robot].filter.peek(t);
      const RobotBody body{r.head<2>(), r(2), r.segment<2>(3), r(5)};
      x << dribbled_position(body, s.dribble_offset_R_m), dribbled_velocity(body, s.dribble_offset_R_m);
      b.dribbled = true;
    } else if (auto wall = bounce_off_walls(data_.walls, s.filter.position(), s.filter.velocity(), s.filter.time(), t,
                                            options_.contact.ball_radius_m, options_.walls)) {
      // Between steps too, a ball does not roll through a known wall (the
      // next step's prediction bounces it the same way).
      x << position_after(*wall, t), wall->v_out_m_s;
    }
    b.p_F_m << x.head<2>(), options_.contact.ball_radius_m;
    b.v_F_m_s << x.tail<2>(), 0.0;
    b.covariance = s.filter.covariance_with_gap(options_.ball_filter);
    const KickWatch& k = data_.kick_watch;
    if (k.active && k.track_id == s.track_id && k.p_chip > 0.0 && !b.dribbled) {
      // Not yet told a chip from a kick along the floor: the mixture of
      // both (the mean that errs least on average), its spread added.
      const double g = options_.chips.filter.gravity_m_s2;
      Eigen::Vector3d p_air = k.tentative.position_at(t, g);
      p_air.z() = std::max(p_air.z(), options_.contact.ball_radius_m);
      const Eigen::Vector3d v_air = k.tentative.velocity_at(t, g);
      const Eigen::Vector3d dp = p_air - b.p_F_m;
      b.p_F_m += k.p_chip * dp;
      b.v_F_m_s += k.p_chip * (v_air - b.v_F_m_s);
      b.covariance.topLeftCorner<2, 2>() += k.p_chip * (1.0 - k.p_chip) * dp.head<2>() * dp.head<2>().transpose();
    }
    // Visibility: the running share of expected frames that saw the ball,
    // fading once the estimate is carried by the predictor alone.
    const double unseen = t - s.t_last_seen_s;
    b.visibility = s.visibility * (unseen <= 0.02 ? 1.0 : std::exp(-(unseen - 0.02) / 0.2));
    b.score = s.score;
    out.balls.push_back(b);
  };
  if (data_.primary >= 0 && data_.balls[data_.primary].active) emit_ball(data_.balls[data_.primary]);
  for (int j = 0; j < kMaxBallSlots; ++j) {
    const BallSlot& s = data_.balls[j];
    if (j == data_.primary || !s.active || s.seen_count < options_.balls.min_seen_to_become_primary) continue;
    emit_ball(s);
  }
}

}  // namespace vigil
