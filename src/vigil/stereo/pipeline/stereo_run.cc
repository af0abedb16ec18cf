#include "vigil/stereo/pipeline/stereo_run.h"

#include <cmath>

namespace vigil {

StereoRunSummary run_stereo(FrameMatcher& frames, const std::vector<ImpactReport>& impacts,
                            StereoTracker& tracker, StereoCsvWriter& out, const StereoRunOptions& options) {
  StereoRunSummary s;
  // Impacts are instantaneous events (a microphone's click): the tracker
  // holds them until the first field or output after their time.
  for (const ImpactReport& impact : impacts) tracker.report_impact(impact);

  const double dt_out = 1.0 / options.rate_hz;
  double latency = options.latency_s;
  double next_output = NAN;
  double last_field_t = NAN;
  double period = 0.0;
  std::vector<ImageView> views;

  auto emit_until = [&](double t_end) {
    // Outputs on the grid strictly before t_end, from the current estimate.
    while (next_output < t_end) {
      const std::vector<StereoBallEstimate> balls = tracker.state_at(next_output);
      out.write_tracks(next_output, balls);
      ++s.outputs;
      s.output_rows += static_cast<long>(balls.size());
      next_output += dt_out;
    }
  };

  while (!(options.should_stop && options.should_stop())) {
    auto set = frames.next();
    if (!set) break;
    const double t = set->t_capture_s;
    if (std::isnan(latency) || latency < 0.0) {
      // One field period, from the first two fields.
      if (std::isnan(last_field_t)) {
        latency = NAN;
      } else {
        latency = t - last_field_t;
      }
    }
    if (!std::isnan(next_output) && !std::isnan(latency)) emit_until(t + latency);
    views.clear();
    for (const CapturedImage& img : set->images) views.push_back(img.view());
    const FieldReport r = tracker.process(t, views);
    if (s.fields == 0) s.first_t_s = t;
    s.last_t_s = t;
    ++s.fields;
    s.window_pixels += r.window_pixels;
    s.search_pixels += r.search_pixels;
    s.windows += r.windows;
    s.valid += r.valid;
    s.empty += r.empty;
    s.not_a_ball += r.not_a_ball;
    s.truncated += r.truncated;
    s.out_of_frame += r.out_of_frame;
    s.impacts_reported += r.impacts_reported;
    s.impacts_detected += r.impacts_detected;
    s.manoeuvres += r.manoeuvres;
    s.manoeuvres_undone += r.manoeuvres_undone;
    s.searches += r.searched;
    s.acquired += r.acquired;
    s.reacquired += r.reacquired;
    s.lost += r.lost;
    s.second_looks += r.second_looks;
    s.edge_cuts += r.edge_cuts;
    s.wide_looks += r.wide_looks;
    out.write_field(r);
    if (options.on_field) options.on_field(r, s.fields);
    if (std::isnan(next_output) && !std::isnan(latency)) {
      // This field's estimate becomes available at its time plus L: the
      // first output. (With a measured latency, that is the second field.)
      next_output = std::ceil((t + latency) * options.rate_hz - 1e-9) / options.rate_hz;
    }
    if (!std::isnan(last_field_t)) period = t - last_field_t;
    last_field_t = t;
  }
  // After the last field, outputs go on until the next field would have
  // been available.
  if (!std::isnan(next_output)) emit_until(last_field_t + latency + period);
  s.latency_s = std::isnan(latency) ? 0.0 : latency;
  s.unmatched_frames = frames.unmatched();
  s.out_of_order = tracker.fields_out_of_order();
  return s;
}

}  // namespace vigil
