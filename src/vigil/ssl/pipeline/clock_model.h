// The mapping from the clock packets are received on to the clock of the
// source that stamped them (SSL-Vision's t_capture), with its drift.
//
// Every packet gives one point: receive - t_capture = clock offset +
// latency. Latency is never negative, so the points lie on or above a line
// (the offset plus the smallest latency) whose slope is the drift between
// the two clocks; simulators' capture clocks run at whatever rate the CPU
// allows (grSim's about 2 % slower than the wall), and vision PCs drift too.
// The model is that line: the lower envelope of the points over a sliding
// horizon, fitted as the linear program "below every point, as high as
// possible on average" (its solution is the edge of the points' lower
// convex hull above their mean receive time). Packets below the line by
// more than a step, several in a row and agreeing with each other, or every
// packet above it by more than a step for half a second, mean the source's
// clock jumped: the model starts again from them (one packet far below
// alone is set aside as a stray); every
// packet of the last second a little above it means the offset rose
// by as much (grSim's clock stalls now and then): the older points are
// raised to match.
//
// Core code: no clock is read; the caller gives both times.
#pragma once

#include <cstddef>
#include <deque>
#include <span>
#include <vector>

namespace vigil {

struct ClockModelOptions {
  double horizon_s = 8.0;       // receive time the envelope is fitted over
  double bucket_s = 0.05;       // one lowest point kept per bucket of receive time
  double min_span_s = 0.3;      // below this span only the offset is estimated, not the drift
  double max_drift = 0.10;      // |drift| is clamped to this (10 %)
  double step_s = 0.05;  // a point this far off the envelope may be a clock step:
  /// below it (received before it was captured, by the model): when this
  /// many in a row agree with each other; one alone is set aside (a stray);
  std::size_t step_confirm_points = 3;
  /// above it (late): when every point has been that late for this long,
  /// from the first of them (latency jitter and bursts leave some near).
  double step_confirm_s = 0.5;
  /// Every point of the last shift_confirm_s above the envelope by more
  /// than shift_s: the offset rose (the source's clock lost time, a hiccup
  /// of a simulator, or the network's latency grew); the older points are
  /// raised by as much, keeping the drift, instead of waiting a horizon for
  /// them to age out.
  double shift_s = 0.003;
  double shift_confirm_s = 1.0;
  double latency_window_s = 1.0;  // the latency status is the median over this much receive time
};

/// One packet: when it was received, and receive - t_capture.
struct ClockPoint {
  double receive_s = 0.0, offset_s = 0.0;
};

/// receive - capture as a line of the receive time.
struct ClockLine {
  double reference_s = 0.0, offset_s = 0.0, drift = 0.0;
  double at(double receive_s) const { return offset_s + drift * (receive_s - reference_s); }
};

/// The line below every point that is as high as possible on average (a
/// linear program; its solution is the edge of the points' lower convex
/// hull above their mean receive time), its slope clamped to max_drift;
/// over less than min_span_s, or fewer than 3 points, the lowest offset
/// with no drift. points: in receive order, not empty. hull: scratch.
ClockLine fit_lower_envelope(std::span<const ClockPoint> points, const ClockModelOptions& options,
                             std::vector<ClockPoint>& hull);

/// What the model uses, for status lines and the live view.
struct ClockStatus {
  bool ready = false;
  double offset_s = 0.0;   // receive - capture at the newest point, on the envelope
  double drift = 0.0;      // d(receive - capture)/d(receive): 0.02 = the source's clock 2 % slow
  double latency_s = 0.0;  // median height of recent points above the envelope (latency jitter)
  double span_s = 0.0;     // receive time the fit covers
  std::size_t points = 0;  // accepted
  std::size_t rejected = 0;  // non-finite times
  std::size_t steps = 0;   // restarts after a clock step
  std::size_t set_aside = 0;  // far-off points no others agreed with (stray packets), or not yet
  std::size_t shifts = 0;  // rises of the offset followed (shift_s)
};

class ClockModel {
 public:
  explicit ClockModel(ClockModelOptions options = {}) : options_(options) {}

  /// One packet: when it was received and the source's time in it. False
  /// (and counted) for a non-finite time.
  bool observe(double receive_s, double capture_s);
  bool ready() const { return !buckets_.empty(); }
  /// The source's clock at receive time receive_s (ready() first).
  double to_capture(double receive_s) const { return receive_s - offset_at(receive_s); }
  /// receive - capture on the envelope at receive_s.
  double offset_at(double receive_s) const { return line_.at(receive_s); }
  ClockStatus status() const;

 private:
  void restart();
  void add(const ClockPoint& p);
  void follow_a_rise(double receive_s);

  ClockModelOptions options_;
  std::vector<ClockPoint> buckets_;  // the lowest point of each bucket, oldest first (a few hundred)
  std::deque<ClockPoint> recent_;    // every point of the latency window
  ClockLine line_;
  std::vector<ClockPoint> candidates_;  // points in a row far below that agree: a step, once there are enough
  bool late_run_ = false;               // every point since late_since_s_ far above the envelope
  double late_since_s_ = 0.0;
  std::vector<ClockPoint> hull_;     // reused
  std::size_t points_ = 0, rejected_ = 0, steps_ = 0, shifts_ = 0, set_aside_ = 0;
};

}  // namespace vigil
