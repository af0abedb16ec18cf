#pragma once
// Glue for the juggling sensor: matched image sets -> StereoTracker ->
// outputs at a fixed rate, as the robot would receive them.
//
// Latency compensation (paper 000, section 2.3). A field captured at t_k is
// processed and its estimate available at t_k + L. An output at time t uses
// the newest estimate available at t and extrapolates it to t:
//   w(t) = F^(t - t_k)(w_hat_k),  t in [t_k + L, t_{k+1} + L).
// So the outputs are what a robot running at `rate_hz` would have had, and
// their error against the truth at t includes the latency, as it should.

#include <functional>
#include <vector>

#include "vigil/stereo/measurements/impact.h"
#include "vigil/stereo/sources/image_sequence.h"
#include "vigil/stereo/sinks/stereo_csv.h"
#include "vigil/stereo/world/stereo_tracker.h"

namespace vigil {

struct StereoRunOptions {
  double rate_hz = 1000.0;
  /// L above. Negative: one field period, measured from the first fields
  /// (the paper's centroid is one to two fields old when it arrives).
  double latency_s = -1.0;
  /// Called after every field (progress, figures); may be empty.
  std::function<void(const FieldReport&, long fields_done)> on_field;
  /// Asked before every field; true ends the run as if the cameras had (a
  /// live run stopped by Ctrl-C). May be empty.
  std::function<bool()> should_stop;
};

struct StereoRunSummary {
  long fields = 0;
  long outputs = 0;           // output instants
  long output_rows = 0;       // ball rows written
  long unmatched_frames = 0;  // frames without partners in the other cameras
  long out_of_order = 0;
  long window_pixels = 0, search_pixels = 0;
  long windows = 0, valid = 0, empty = 0, not_a_ball = 0, truncated = 0, out_of_frame = 0;
  long impacts_reported = 0, impacts_detected = 0;
  long manoeuvres = 0;  // fields updated again with a widened velocity (manoeuvre retry)
  long manoeuvres_undone = 0;  // of them, undone the field after (an outlier in one camera)
  long searches = 0, acquired = 0, reacquired = 0, lost = 0;
  long second_looks = 0, edge_cuts = 0;  // cut blobs measured again; of them, balls cut by the image border
  long wide_looks = 0;                    // failed windows placed again for the whole mixture
  double latency_s = 0.0;
  double first_t_s = 0.0, last_t_s = 0.0;
};

StereoRunSummary run_stereo(FrameMatcher& frames, const std::vector<ImpactReport>& impacts,
                            StereoTracker& tracker, StereoCsvWriter& out, const StereoRunOptions& options);

}  // namespace vigil
