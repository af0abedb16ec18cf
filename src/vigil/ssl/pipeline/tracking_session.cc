#include "vigil/ssl/pipeline/tracking_session.h"

namespace vigil {

void TrackingSession::on_frame(const CameraFrame& frame, const OutputTag& tag) {
  tracker_.add_frame(frame);
  waiting_.push_back(tag);
  emit_ready();
}

void TrackingSession::emit_ready() {
  const double tol = tracker_.options().same_instant_tolerance_s;
  while (!waiting_.empty()) {
    const OutputTag& tag = waiting_.front();
    // Still part of the group the tracker is collecting: not estimated yet.
    if (tracker_.has_pending() && std::abs(tag.t_capture_s - tracker_.pending_time_s()) <= tol) break;
    tracker_.state_at(tag.t_capture_s, state_);
    emit_(tag, state_);
    waiting_.pop_front();
  }
}

void TrackingSession::finish() {
  tracker_.flush();
  emit_ready();
}

}  // namespace vigil
