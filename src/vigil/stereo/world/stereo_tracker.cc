#include "vigil/stereo/world/stereo_tracker.h"

#include "vigil/stereo/cameras/sphere_image.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace vigil {

bool StereoTrackerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = "StereoTrackerOptions: " + what;
    return false;
  };
  if (!(ball_radius_m > 0.0)) return fail("ball_radius_m must be > 0, got " + std::to_string(ball_radius_m));
  if (!(exposure_s >= 0.0)) return fail("exposure_s must be >= 0, got " + std::to_string(exposure_s));
  if (!(gate_chi2 > 0.0)) return fail("gate_chi2 must be > 0, got " + std::to_string(gate_chi2));
  if (confirm_fields < 1) return fail("confirm_fields must be >= 1, got " + std::to_string(confirm_fields));
  if (max_missed_fields < 1) return fail("max_missed_fields must be >= 1, got " + std::to_string(max_missed_fields));
  if (search_interval_fields < 1)
    return fail("search_interval_fields must be >= 1, got " + std::to_string(search_interval_fields));
  if (!(manoeuvre_velocity_sigma_m_s >= 0.0))
    return fail("manoeuvre_velocity_sigma_m_s must be >= 0, got " + std::to_string(manoeuvre_velocity_sigma_m_s));
  if (expected_balls < 0) return fail("expected_balls must be >= 0, got " + std::to_string(expected_balls));
  std::string sub;
  if (!windows.IsValid(&sub)) return fail(sub);
  if (!search.IsValid(&sub)) return fail(sub);
  if (!flight.held.IsValid(&sub)) return fail(sub);
  if (!flight.quiet.IsValid(&sub)) return fail(sub);
  if (!impact_learning.IsValid(&sub)) return fail(sub);
  return true;
}

double StereoBallEstimate::sigma_m() const { return std::sqrt(position_covariance_m2.trace() / 3.0); }

namespace {

double largest_sigma_m(const Eigen::Matrix3d& P) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(P, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, es.eigenvalues()(2)));
}

}  // namespace

namespace {
// A flight measured in fewer stereo fields than this says too little of the
// impact before it to teach the law.
constexpr int kLawCheckMinStereoFields = 6;
}  // namespace

StereoTracker::StereoTracker(CameraRig rig, const StereoTrackerOptions& options)
    : rig_(std::move(rig)), o_(options), windows_(options.windows) {
  std::string error;
  if (!o_.IsValid(&error)) throw std::invalid_argument(error);
  if (rig_.size() < 2)
    throw std::invalid_argument("StereoTracker: the rig needs at least two cameras, has " +
                                std::to_string(rig_.size()));
  impact_law_ = ImpactLawEstimator(o_.flight.impact_law(), o_.impact_learning);
}

ImpactLaw StereoTracker::impact_law() const {
  return o_.learn_impact_law ? impact_law_.law() : o_.flight.impact_law();
}

void StereoTracker::apply_reported_impact(Track& track, const ImpactReport& impact) {
  // A rival from the last field predates the impact: it would fly through it.
  track.rival.reset();
  track.filter.predict(impact.t_s);
  if (track.law_check && track.law_check->stereo_fields >= kLawCheckMinStereoFields) {
    // The flight since the last impact, measured on its own, against the
    // law's prediction of it: the law's error at that impact.
    Track::LawCheck& c = *track.law_check;
    c.measured.predict(impact.t_s);
    c.predicted.predict(impact.t_s);
    ImpactSample sample;
    sample.normal = c.normal;
    sample.approach_speed_m_s = c.approach_speed_m_s;
    sample.restitution_used = c.restitution_used;
    sample.velocity_error_m_s = c.measured.state().velocity() - c.predicted.state().velocity();
    sample.observer_velocity_variance = c.measured.state().P.bottomRightCorner<3, 3>().trace() / 3.0;
    sample.prior_velocity_variance = c.prior_velocity_variance;
    impact_law_.add(sample);
  }
  track.law_check.reset();
  const Eigen::Vector3d v_before = track.filter.state().velocity();
  const Eigen::Matrix3d P_v_before = track.filter.state().P.bottomRightCorner<3, 3>();
  const ImpactLaw law = impact_law();
  track.filter.apply_impact(impact.body, law);
  track.last_impact = Track::AppliedImpact{impact.t_s, v_before, track.filter.state().velocity()};
  if (!impact.body || !o_.learn_impact_law) return;
  const Eigen::Vector3d v_body = impact.body->velocity_m_s;
  if (!(v_body.norm() > 1e-6)) return;
  Track::LawCheck c;
  c.normal = v_body.normalized();
  c.approach_speed_m_s = -(v_before - v_body).dot(c.normal);
  // Nothing reversed, or too slow to measure e by: nothing to learn.
  if (!(c.approach_speed_m_s > o_.impact_learning.min_approach_speed_m_s)) return;
  c.restitution_used = law.restitution;
  // What the velocity's uncertainty before the impact puts into the sample:
  // it is mapped through A = I - (1 + e) n n^T, as apply_impact does.
  const Eigen::Matrix3d A = Eigen::Matrix3d::Identity() - (1.0 + law.restitution) * c.normal * c.normal.transpose();
  c.prior_velocity_variance = (A * P_v_before * A.transpose()).trace() / 3.0;
  // One flight model, the quiet one's noise: the flight's own ballistic fit.
  BallisticFilterOptions plain = o_.flight;
  plain.held.enabled = false;
  plain.quiet.enabled = false;
  if (o_.flight.quiet.enabled) plain.accel_sigma_m_s2 = o_.flight.quiet.accel_sigma_m_s2;
  const BallisticState& s = track.filter.state();
  c.measured = BallisticFilter(plain);
  c.measured.init(impact.t_s, s.position(), s.position_covariance(), s.velocity(),
                  o_.flight.unknown_impact_velocity_sigma_m_s);
  c.predicted = BallisticFilter(plain);
  c.predicted.init(impact.t_s, s.position(), s.position_covariance(), s.velocity(), 0.0);
  track.law_check = std::move(c);
}

double StereoTracker::expected_radius_px(const PinholeCamera& camera, const Eigen::Vector3d& p) const {
  const double depth = camera.to_camera(p).z();
  return depth > 1e-3 ? o_.ball_radius_m * camera.focal_px() / depth : 0.0;
}


void StereoTracker::report_impact(const ImpactReport& impact) {
  auto it = std::upper_bound(pending_impacts_.begin(), pending_impacts_.end(), impact.t_s,
                             [](double t, const ImpactReport& r) { return t < r.t_s; });
  pending_impacts_.insert(it, impact);
}

StereoTracker::Track* StereoTracker::track_for_impact(const ImpactReport& impact,
                                                      std::vector<Track>& tracks) const {
  Track* best = nullptr;
  double best_score = 1e300;
  for (Track& t : tracks) {
    if (t.status == Status::kCoasting) continue;
    const BallisticState s = t.filter.peek(impact.t_s);
    if (impact.body) {
      const double d = (s.position() - impact.body->position_m).norm();
      if (d < o_.impact_radius_m && d < best_score) best_score = d, best = &t;
    } else if (s.velocity().z() < 0.0 && s.position().z() < best_score) {
      // A bat meets a falling ball at the bottom of its flight.
      best_score = s.position().z();
      best = &t;
    }
  }
  return best;
}

void StereoTracker::apply_impacts_until(double t_s, FieldReport& report) {
  std::size_t n = 0;
  for (; n < pending_impacts_.size() && pending_impacts_[n].t_s <= t_s; ++n) {
    const ImpactReport& impact = pending_impacts_[n];
    if (Track* track = track_for_impact(impact, tracks_)) {
      apply_reported_impact(*track, impact);
      ++report.impacts_reported;
    }
  }
  pending_impacts_.erase(pending_impacts_.begin(), pending_impacts_.begin() + static_cast<long>(n));
}

ExposureModel StereoTracker::exposure_model(Track& track, double t_mid_s) {
  const double half = 0.5 * o_.exposure_s;
  if (!(half > 0.0)) return {};
  // Applied already (at or before mid-exposure): the state is after it.
  if (track.last_impact && t_mid_s - track.last_impact->t_s < half)
    return exposure_model_for_impact(t_mid_s, o_.exposure_s, track.last_impact->t_s,
                                     track.last_impact->v_before_m_s, track.last_impact->v_after_m_s);
  // Still pending (after mid-exposure, inside it): the state is before it;
  // the velocity after it from the same restitution model that will apply it.
  for (const ImpactReport& impact : pending_impacts_) {
    if (impact.t_s <= t_mid_s) continue;
    if (impact.t_s >= t_mid_s + half) break;
    const Track* target = track_for_impact(impact, tracks_);
    if (!target || target->id != track.id) continue;
    BallisticFilter f = track.filter;
    f.predict(impact.t_s);
    const Eigen::Vector3d v_before = f.state().velocity();
    f.apply_impact(impact.body, impact_law());
    return exposure_model_for_impact(t_mid_s, o_.exposure_s, impact.t_s, v_before, f.state().velocity());
  }
  return {};
}

FieldReport StereoTracker::process(double t_capture_s, std::span<const ImageView> images) {
  FieldReport report;
  report.t_capture_s = t_capture_s;
  if (!(t_capture_s > last_t_s_) || static_cast<int>(images.size()) != rig_.size()) {
    ++out_of_order_;
    return report;
  }
  last_t_s_ = t_capture_s;
  ++fields_;
  const double t_mid = t_capture_s;

  // 1. impacts, 2. predict (inside measure_windows), 3.-4. place and measure
  apply_impacts_until(t_mid, report);
  std::vector<BallisticFilter> before;
  before.reserve(tracks_.size());
  for (const Track& t : tracks_) before.push_back(t.filter);
  measure_windows(t_mid, images, report);

  // 5. update each track from its own windows
  std::vector<WindowRecord*> mine;
  for (std::size_t k = 0; k < tracks_.size(); ++k) {
    Track& track = tracks_[k];
    if (track.status == Status::kCoasting) continue;
    mine.clear();
    for (WindowRecord& r : report.window_records)
      if (r.track_id == track.id) mine.push_back(&r);
    const bool flying = track.status == Status::kTracked;
    Track saved = track;
    BallisticFilter last = before[k];
    const int gated_before = report.gated_out;
    bool impact_found = false;
    update_track(track, t_mid, mine, report);
    if (saved.rival) decide_rival(track, saved, last, gated_before, t_mid, mine, report);
    // Every valid centroid failed the gate of a confirmed ball: a hit nobody
    // reported. Assume it halfway between the last field and this one, with
    // the velocity unknown again, and try once more.
    const bool any_valid = std::any_of(mine.begin(), mine.end(), [](const WindowRecord* r) {
      return r->verdict == WindowVerdict::kValid;
    });
    if (flying && o_.detect_impacts && any_valid && count_used(mine) == 0) {
      const UpdateOutcome first = outcome_of(track, mine, report);
      BallisticFilter hit = last;
      hit.predict(0.5 * (hit.time() + t_mid));
      hit.apply_impact(std::nullopt);
      hit.predict(t_mid);
      update_again(track, saved, std::move(hit), gated_before, t_mid, mine, report);
      // A real hit shows in every camera: with the velocity unknown, one
      // camera's centroid alone is as likely another ball passing through
      // the window (a crossing) as this ball hit.
      const long used = count_used(mine);
      if (used >= 2) {
        ++report.impacts_detected;
        impact_found = true;
        track.law_check.reset();  // the flight after the reported impact ended here
      } else {  // not an impact after all: keep the plain prediction
        restore(track, first, mine, report);
      }
    }
    if (flying && !impact_found && o_.manoeuvre_velocity_sigma_m_s > 0.0)
      retry_manoeuvre(track, saved, last, gated_before, t_mid, mine, report);
  }

  // 6. search, 7. prune
  search(t_mid, images, report);
  prune(t_mid, report);
  for (const Track& t : tracks_) report.tracked += t.status == Status::kTracked ? 1 : 0;
  return report;
}

namespace {
// Widenings the manoeuvre retry tries, in units of manoeuvre_velocity_sigma_m_s.
constexpr double kManoeuvreLadder[] = {0.03, 0.1, 0.3, 1.0};
}  // namespace

void StereoTracker::predict_for_field(BallisticFilter& filter, bool out_of_view, double t_s) {
  // Out of every camera's view last field, or cut by its border (hands are
  // in view): leaving or entering it, in flight.
  if (out_of_view) filter.predict_in_flight(t_s);
  else filter.predict(t_s);
}

long StereoTracker::count_used(std::span<WindowRecord* const> records) {
  return std::count_if(records.begin(), records.end(), [](const WindowRecord* r) { return r->used; });
}

void StereoTracker::update_again(Track& track, const Track& base, BallisticFilter filter, int gated_before,
                                 double t_mid_s, std::span<WindowRecord* const> records, FieldReport& report) {
  track = base;
  track.filter = std::move(filter);
  report.gated_out = gated_before;
  update_track(track, t_mid_s, records, report);
}

void StereoTracker::decide_rival(Track& track, Track& saved, BallisticFilter& last, int gated_before,
                                 double t_mid_s, std::span<WindowRecord* const> records, FieldReport& report) {
  const UpdateOutcome main = outcome_of(track, records, report);
  Track rival = *saved.rival;
  rival.rival.reset();
  const BallisticFilter rival_last = rival.filter;
  predict_for_field(rival.filter, rival.out_of_view, t_mid_s);
  update_again(track, rival, rival.filter, gated_before, t_mid_s, records, report);
  const bool rival_wins = track.field_used > main.track.field_used ||
                          (track.field_used == main.track.field_used &&
                           track.field_log_likelihood > main.track.field_log_likelihood);
  if (rival_wins) {
    ++report.manoeuvres_undone;
    // The retries below start from the rival's state.
    saved = rival;
    last = rival_last;
    return;
  }
  restore(track, main, records, report);
  track.rival.reset();
  saved.rival.reset();
}

void StereoTracker::retry_manoeuvre(Track& track, const Track& pre_update, const BallisticFilter& last,
                                    int gated_before, double t_mid_s, std::span<WindowRecord* const> records,
                                    FieldReport& report) {
  const long valid = std::count_if(records.begin(), records.end(), [](const WindowRecord* r) {
    return r->verdict == WindowVerdict::kValid;
  });
  const long used = count_used(records);
  // Only a ball another camera confirms: with no centroid used the impact
  // retry has decided; with all used there is nothing to retry.
  if (used == 0 || used >= valid) return;
  const UpdateOutcome first = outcome_of(track, records, report);
  // The smallest manoeuvre that makes another camera agree: a glint beside
  // the ball in one camera is explained by a small velocity change as well
  // as by a large one, and a large widening throws away what the flight
  // taught about the velocity (with a low process noise, everything).
  for (double scale : kManoeuvreLadder) {
    // From the state before this field's prediction (after its impacts), so
    // that the velocity change shows in the predicted position as well.
    BallisticFilter widened = last;
    widened.widen_velocity(scale * o_.manoeuvre_velocity_sigma_m_s);
    predict_for_field(widened, pre_update.out_of_view, t_mid_s);
    update_again(track, pre_update, std::move(widened), gated_before, t_mid_s, records, report);
    if (count_used(records) > used) {
      ++report.manoeuvres;
      // A manoeuvre the law did not foresee: this flight no longer measures
      // the impact before it. (The rival keeps its own check.)
      track.law_check.reset();
      track.rival = std::make_shared<const Track>(first.track);
      return;
    }
  }
  restore(track, first, records, report);
}

StereoTracker::UpdateOutcome StereoTracker::outcome_of(const Track& track, std::span<WindowRecord* const> records,
                                                       const FieldReport& report) {
  UpdateOutcome o{track, report.gated_out, {}, report.track_points.back()};
  for (const WindowRecord* r : records) o.used.push_back(r->used);
  return o;
}

void StereoTracker::restore(Track& track, const UpdateOutcome& outcome, std::span<WindowRecord* const> records,
                            FieldReport& report) {
  track = outcome.track;
  report.gated_out = outcome.gated_out;
  for (std::size_t i = 0; i < records.size(); ++i) records[i]->used = outcome.used[i];
  // The retry's update_track replaced this track's point with its own.
  std::erase_if(report.track_points, [&](const FieldReport::TrackPoint& p) { return p.track_id == track.id; });
  report.track_points.push_back(outcome.point);
}

void StereoTracker::measure_windows(double t_mid_s, std::span<const ImageView> images,
                                    FieldReport& report) {
  std::vector<WindowRequest> requests;
  std::vector<int> request_track;
  std::vector<Window> windows;
  std::vector<WindowMeasurement> measurements;
  std::vector<std::optional<WindowRequest>> wide;  // per request: the whole mixture's, when wider
  for (Track& track : tracks_) {
    if (track.status == Status::kCoasting) continue;
    predict_for_field(track.filter, track.out_of_view, t_mid_s);
  }
  for (Track& track : tracks_) {
    track.camera_failures.resize(rig_.size(), 0);
  }
  for (int c = 0; c < rig_.size(); ++c) {
    requests.clear();
    request_track.clear();
    wide.clear();
    for (const Track& track : tracks_) {
      if (track.status == Status::kCoasting) continue;
      const BallisticState s = o_.wide_look ? track.filter.window_state() : track.filter.state();
      const std::optional<WindowRequest> r = window_request(track, c, s);
      if (!r) continue;  // behind this camera: nothing to look at
      requests.push_back(*r);
      request_track.push_back(track.id);
      const bool narrower = o_.wide_look && (s.P - track.filter.state().P).norm() > 0.0;
      wide.push_back(narrower ? window_request(track, c, track.filter.state()) : std::nullopt);
    }
    if (requests.empty()) continue;
    windows_.place_into(requests, images[c].width, images[c].height, windows);
    windows_.measure_into(images[c], windows, measurements);
    if (o_.second_look || o_.edge_cut) second_look(images[c], requests, windows, measurements, report);
    if (o_.wide_look) wide_look(images[c], requests, wide, windows, measurements, report);
    for (std::size_t i = 0; i < windows.size(); ++i) {
      WindowRecord rec;
      rec.track_id = request_track[i];
      rec.camera = c;
      rec.window = windows[i];
      rec.verdict = measurements[i].verdict;
      rec.predicted_px = requests[i].predicted_px;
      rec.centroid_px = measurements[i].centroid_px;
      rec.covariance_px2 = measurements[i].covariance_px2;
      rec.out_of_frame = measurements[i].out_of_frame;
      rec.edge_cut = measurements[i].edge_cut;
      rec.pixels_examined = measurements[i].moments.pixels_examined;
      report.window_pixels += rec.pixels_examined;
      ++report.windows;
      if (rec.out_of_frame) {
        ++report.out_of_frame;
      } else {
        switch (rec.verdict) {
          case WindowVerdict::kValid: ++report.valid; break;
          case WindowVerdict::kEmpty: ++report.empty; break;
          case WindowVerdict::kNotABall: ++report.not_a_ball; break;
          case WindowVerdict::kTruncated: ++report.truncated; break;
        }
      }
      report.window_records.push_back(rec);
    }
  }
}

std::optional<WindowRequest> StereoTracker::window_request(const Track& track, int c,
                                                           const BallisticState& s) const {
  const PinholeCamera& camera = rig_.camera(c);
  const auto px = camera.project(s.position());
  if (!px) return std::nullopt;
  const Eigen::Matrix<double, 2, 3> J = camera.projection_jacobian(s.position());
  WindowRequest r;
  r.ball_id = track.id;
  r.predicted_px = *px;
  r.covariance_px2 = J * s.position_covariance() * J.transpose();
  r.ball_radius_px = expected_radius_px(camera, s.position());
  const Eigen::Vector2d image_velocity = J * s.velocity();
  r.blur_px = image_velocity.norm() * o_.exposure_s;
  const Eigen::Matrix2d image_velocity_cov = J * s.P.bottomRightCorner<3, 3>() * J.transpose();
  r.blur_direction = known_blur_direction(image_velocity, image_velocity_cov,
                                          windows_.options().ballness.max_orientation_error_rad);
  r.consecutive_failures = track.camera_failures[static_cast<std::size_t>(c)];
  return r;
}

void StereoTracker::wide_look(const ImageView& image, std::span<const WindowRequest> requests,
                              std::span<const std::optional<WindowRequest>> wide, std::vector<Window>& windows,
                              std::vector<WindowMeasurement>& measurements, FieldReport& report) const {
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const WindowMeasurement& m = measurements[i];
    if (!wide[i] || m.out_of_frame || m.verdict == WindowVerdict::kValid) continue;
    Look again = look_again(image, requests, i, *wide[i], report);
    ++report.wide_looks;
    if (again.measurement.verdict == WindowVerdict::kValid) keep_look(i, std::move(again), windows, measurements, report);
  }
}

void StereoTracker::second_look(const ImageView& image, std::span<const WindowRequest> requests,
                                std::vector<Window>& windows, std::vector<WindowMeasurement>& measurements,
                                FieldReport& report) const {
  const PixelRect frame{0, 0, image.width, image.height};
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const WindowMeasurement& m = measurements[i];
    if (m.out_of_frame || m.verdict != WindowVerdict::kTruncated) continue;
    if (!m.moments.touches_window_edge || m.moments.touches_excised) continue;
    const PixelRect& b = m.moments.bright_bbox;
    const bool cut_by_image = b.x0 <= frame.x0 || b.y0 <= frame.y0 || b.x1 >= frame.x1 || b.y1 >= frame.y1;
    if (cut_by_image ? !o_.edge_cut : !o_.second_look) continue;
    if (cut_by_image && !o_.edge_cut_leaving) {
      // Only a ball entering the view: one leaving it was measured whole up
      // to the cut (for a young track, only a few fields).
      const Eigen::Vector2d inward(b.x0 <= frame.x0 ? 1.0 : b.x1 >= frame.x1 ? -1.0 : 0.0,
                                   b.y0 <= frame.y0 ? 1.0 : b.y1 >= frame.y1 ? -1.0 : 0.0);
      if (!(requests[i].blur_direction.dot(inward) > 0.0)) continue;
    }
    // The cut blob's centroid lies within a ball radius of the ball's
    // centre: a window for that error, the ball and its blur, read at full
    // resolution (the first window may have been large and coarse).
    WindowRequest q = requests[i];
    q.predicted_px = m.centroid_px;
    const double r = std::max(q.ball_radius_px, 1.0);
    const double n = windows_.options().n_sigma;
    q.covariance_px2 = Eigen::Matrix2d::Identity() * (r * r / (n * n));
    q.consecutive_failures = 0;
    Look again = look_again(image, requests, i, q, report);
    ++report.second_looks;
    WindowMeasurement& m2 = again.measurement;
    const Window& placed = again.window;
    if (cut_by_image) {
      // Cut by the image edge: looking again shows no more of it, but its
      // visible part and the predicted radius place its centre.
      if (m2.verdict != WindowVerdict::kTruncated) continue;
      const auto ball = edge_cut_ball(m2.moments, placed.expected, placed.rect, frame,
                                      windows_.options().ballness, o_.edge_cut_limits,
                                      windows_.options().centroid_noise);
      if (!ball) continue;
      m2.verdict = WindowVerdict::kValid;
      m2.centroid_px = ball->centre_px;
      m2.covariance_px2 = ball->covariance_px2;
      m2.edge_cut = true;
      ++report.edge_cuts;
    } else if (m2.verdict != WindowVerdict::kValid) {
      continue;
    }
    keep_look(i, std::move(again), windows, measurements, report);
  }
}

StereoTracker::Look StereoTracker::look_again(const ImageView& image, std::span<const WindowRequest> requests,
                                              std::size_t i, const WindowRequest& request,
                                              FieldReport& report) const {
  // The other windows stay as they were placed, so that the overlap order
  // and the excised rectangles are those of the new window.
  std::vector<WindowRequest> again(requests.begin(), requests.end());
  again[i] = request;
  std::vector<Window> placed;
  windows_.place_into(again, image.width, image.height, placed);
  Look look{placed[i], windows_.measure_one(image, placed[i])};
  report.window_pixels += look.measurement.moments.pixels_examined;
  return look;
}

void StereoTracker::keep_look(std::size_t i, Look look, std::vector<Window>& windows,
                              std::vector<WindowMeasurement>& measurements, FieldReport& report) {
  // The window record counts the measurement kept: the one it replaces was
  // read too, and the new one is counted there instead of here.
  report.window_pixels += measurements[i].moments.pixels_examined - look.measurement.moments.pixels_examined;
  windows[i] = std::move(look.window);
  measurements[i] = std::move(look.measurement);
}

void StereoTracker::update_track(Track& track, double t_mid_s, std::span<WindowRecord* const> records,
                                 FieldReport& report) {
  bool measured = false;
  bool any_in_frame = false;
  bool any_wholly_in_frame = false;
  const Eigen::Vector3d predicted_m = track.filter.state().position();
  std::vector<PixelObservation> raw;
  const ExposureModel exposure = exposure_model(track, t_mid_s);
  // A rival lives for one field (decide_rival has weighed it by now).
  track.rival.reset();
  if (track.law_check) {
    track.law_check->measured.predict(t_mid_s);
    track.law_check->centroids_this_field = 0;
  }
  track.field_used = 0;
  track.field_log_likelihood = 0.0;
  for (WindowRecord* r : records) {
    r->used = false;
    // A window of a ball predicted outside the image may still overlap it;
    // failing to see a ball that is (probably) not there is no miss.
    if (r->window.predicted_in_frame) any_in_frame = true;
    // Hands are in view: a ball whose image the border cuts (or that lies
    // beyond it) in every camera is in flight, leaving or entering the view.
    if (rig_.camera(r->camera).in_image(r->predicted_px, r->window.expected.radius_px)) any_wholly_in_frame = true;
    if (r->verdict != WindowVerdict::kValid) continue;
    const PinholeCamera& camera = rig_.camera(r->camera);
    // The centre's pixel: the shift varies by 1e-4 px per mm, so the
    // prediction places it well enough.
    const Eigen::Vector2d centre_px =
        o_.sphere_centroid && !r->edge_cut ? Eigen::Vector2d(r->centroid_px - sphere_image_offset_px(camera, predicted_m, o_.ball_radius_m))
                                           : r->centroid_px;
    // The law check's flight is gated on its own: a law that mispredicts
    // must not censor the centroids that would show it.
    if (track.law_check) {
      BallisticFilter& m = track.law_check->measured;
      const auto in_m = m.pixel_innovation(camera, centre_px, r->covariance_px2, exposure);
      if (in_m && in_m->nis <= o_.gate_chi2) {
        m.apply_pixel_update(camera, r->covariance_px2, *in_m, exposure);
        ++track.law_check->centroids_this_field;
      }
    }
    const auto in = track.filter.pixel_innovation(camera, centre_px, r->covariance_px2, exposure);
    if (!in || in->nis > o_.gate_chi2) {
      ++report.gated_out;
      continue;
    }
    ++track.field_used;
    track.field_log_likelihood -= 0.5 * (in->nis + std::log(std::max(in->S.determinant(), 1e-300)));
    track.filter.apply_pixel_update(camera, centre_px, r->covariance_px2, *in, exposure);
    r->used = true;
    measured = true;
    raw.push_back({r->camera, centre_px, std::sqrt(r->covariance_px2(0, 0))});
  }
  for (WindowRecord* r : records) {
    if (!r->window.predicted_in_frame && !r->used) continue;
    int& failures = track.camera_failures[r->camera];
    failures = r->used ? 0 : failures + 1;
  }
  // The latest attempt for this track replaces an earlier one (the impact
  // retry runs this twice).
  std::erase_if(report.track_points, [&](const FieldReport::TrackPoint& p) { return p.track_id == track.id; });
  FieldReport::TrackPoint point;
  point.track_id = track.id;
  point.confirmed = track.status == Status::kTracked;
  point.cameras_used = static_cast<int>(raw.size());
  point.predicted_m = predicted_m;
  point.filtered_m = track.filter.state().position();
  point.held_probability = track.filter.held_probability();
  if (raw.size() >= 2) {
    if (auto tri = rig_.triangulate(raw)) point.raw_m = tri->position_m;
  }
  report.track_points.push_back(point);
  track.seen_last_field = measured;
  track.out_of_view = !records.empty() && !any_wholly_in_frame;
  if (track.law_check) {
    if (track.law_check->centroids_this_field >= 2) ++track.law_check->stereo_fields;
    // Caught: the flight since the impact is over, and with it the sample.
    if (track.filter.held_probability() > 0.5) track.law_check.reset();
  }
  if (measured) {
    // Only a stereo field confirms: one camera does not fix the depth, and a
    // track started next to another ball can follow that ball's image in
    // one camera while its depth is wrong.
    if (raw.size() >= 2) ++track.valid_fields;
    track.missed_fields = 0;
    track.last_seen_t_s = t_mid_s;
    if (track.status == Status::kTentative && track.valid_fields >= o_.confirm_fields)
      track.status = Status::kTracked;
  } else if (any_in_frame) {
    ++track.missed_fields;
  }
}

void StereoTracker::search(double t_mid_s, std::span<const ImageView> images, FieldReport& report) {
  int live = 0;
  bool coasting = false;
  for (const Track& t : tracks_) {
    if (t.status == Status::kCoasting) coasting = true;
    else ++live;
  }
  ++fields_since_search_;
  const bool missing = o_.expected_balls > 0 ? live < o_.expected_balls : false;
  // With the number of balls known and all of them tracked there is nothing
  // to look for; otherwise new balls may enter at any time.
  const bool due = o_.expected_balls == 0 && fields_since_search_ >= o_.search_interval_fields;
  if (!(missing || coasting || due || live == 0)) return;
  fields_since_search_ = 0;
  report.searched = 1;

  // Blobs outside every window of this field, per camera.
  std::vector<std::vector<Blob>> blobs(rig_.size());
  std::vector<PixelRect> skip;
  for (int c = 0; c < rig_.size(); ++c) {
    skip.clear();
    for (const WindowRecord& r : report.window_records)
      if (r.camera == c && !r.window.rect.empty()) skip.push_back(r.window.rect);
    SearchStats stats;
    find_blobs(images[c], o_.search, skip, search_scratch_, blobs[c], &stats);
    report.search_pixels += stats.pixels_examined;
  }

  // Pair blobs across cameras: triangulate, check the rays agree, the point
  // lies in the volume and each blob is as large as a ball at that depth.
  struct Candidate {
    Triangulation tri;
    int cam_a, blob_a, cam_b, blob_b;
  };
  std::vector<Candidate> candidates;
  for (int a = 0; a < rig_.size(); ++a) {
    for (int b = a + 1; b < rig_.size(); ++b) {
      for (std::size_t i = 0; i < blobs[a].size(); ++i) {
        for (std::size_t j = 0; j < blobs[b].size(); ++j) {
          const PixelObservation obs[2] = {{a, {blobs[a][i].cx_px, blobs[a][i].cy_px}, 0.5},
                                           {b, {blobs[b][j].cx_px, blobs[b][j].cy_px}, 0.5}};
          const auto tri = rig_.triangulate(obs);
          if (!tri || tri->rms_reprojection_px > o_.max_pair_reprojection_px) continue;
          if (!o_.volume.contains(tri->position_m)) continue;
          // Each blob must be as large as a ball at that depth. The ballness
          // test proper needs the blur, which a ball nobody tracks has no
          // estimate of: here only the size decides, the windows that
          // follow judge the shape.
          bool sized = true;
          for (const auto& [cam, blob] : {std::pair{a, &blobs[a][i]}, std::pair{b, &blobs[b][j]}}) {
            const double expected = expected_radius_px(rig_.camera(cam), tri->position_m);
            const double radius = std::sqrt(blob->area_px / std::numbers::pi);
            if (!(radius >= o_.min_radius_ratio * expected && radius <= o_.max_radius_ratio * expected))
              sized = false;
          }
          if (sized) candidates.push_back({*tri, a, static_cast<int>(i), b, static_cast<int>(j)});
        }
      }
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return x.tri.rms_reprojection_px < y.tri.rms_reprojection_px;
  });
  std::vector<std::vector<bool>> used(rig_.size());
  for (int c = 0; c < rig_.size(); ++c) used[c].assign(blobs[c].size(), false);
  std::vector<Eigen::Vector3d> accepted;
  for (const Candidate& cand : candidates) {
    if (used[cand.cam_a][cand.blob_a] || used[cand.cam_b][cand.blob_b]) continue;
    const Eigen::Vector3d p = cand.tri.position_m;
    // Already tracked (its window failed this field, or it is still
    // tentative): no second track for the same ball.
    bool known = false;
    for (const Track& t : tracks_) {
      if (t.status == Status::kCoasting) continue;
      const double gate = 3.0 * largest_sigma_m(t.filter.state().position_covariance()) +
                          4.0 * o_.ball_radius_m;
      if ((t.filter.state().position() - p).norm() < gate) known = true;
    }
    for (const Eigen::Vector3d& q : accepted)
      if ((q - p).norm() < 4.0 * o_.ball_radius_m) known = true;
    used[cand.cam_a][cand.blob_a] = used[cand.cam_b][cand.blob_b] = true;
    if (known) continue;
    accepted.push_back(p);

    // A lost ball found again keeps its identity: the coasting track whose
    // prediction explains the point best.
    Track* best = nullptr;
    double best_d2 = o_.reacquire_chi2;
    for (Track& t : tracks_) {
      if (t.status != Status::kCoasting) continue;
      t.filter.predict(t_mid_s);
      const auto in = t.filter.position_innovation(p, cand.tri.covariance_m2);
      if (in.nis < best_d2) best_d2 = in.nis, best = &t;
    }
    if (best) {
      const auto in = best->filter.position_innovation(p, cand.tri.covariance_m2);
      best->filter.apply_position_update(p, cand.tri.covariance_m2, in);
      best->status = Status::kTracked;
      best->missed_fields = 0;
      best->last_seen_t_s = t_mid_s;
      best->seen_last_field = true;
      std::fill(best->camera_failures.begin(), best->camera_failures.end(), 0);
      ++report.reacquired;
      continue;
    }
    Track t;
    t.id = next_id_++;
    t.filter = BallisticFilter(o_.flight);
    t.filter.init(t_mid_s, p, cand.tri.covariance_m2, Eigen::Vector3d::Zero(),
                  o_.flight.init_velocity_sigma_m_s);
    t.valid_fields = 1;
    t.last_seen_t_s = t_mid_s;
    t.seen_last_field = true;
    t.camera_failures.assign(rig_.size(), 0);
    if (t.valid_fields >= o_.confirm_fields) t.status = Status::kTracked;
    tracks_.push_back(std::move(t));
    ++report.acquired;
  }
}

void StereoTracker::prune(double t_mid_s, FieldReport& report) {
  for (Track& t : tracks_) {
    if (t.status == Status::kCoasting) continue;
    const Eigen::Vector3d p = t.filter.state().position();
    const bool lost = t.missed_fields > o_.max_missed_fields ||
                      largest_sigma_m(t.filter.state().position_covariance()) > o_.max_position_sigma_m ||
                      p.z() < o_.volume.min().z();
    if (t.status == Status::kTentative && (t.missed_fields >= 2 || lost)) {
      t.status = Status::kCoasting;
      t.last_seen_t_s = -1e300;  // never seen for real: dropped below
      ++report.dropped;
    } else if (t.status == Status::kTracked && lost) {
      t.status = Status::kCoasting;
      ++report.lost;
    }
  }
  std::erase_if(tracks_, [&](const Track& t) {
    return t.status == Status::kCoasting && t_mid_s - t.last_seen_t_s > o_.coast_s;
  });
}

std::vector<StereoBallEstimate> StereoTracker::state_at(double t_s) const {
  std::vector<Track> tracks = tracks_;
  for (const ImpactReport& impact : pending_impacts_) {
    if (impact.t_s > t_s) break;
    if (Track* track = track_for_impact(impact, tracks)) {
      track->filter.predict(impact.t_s);
      track->filter.apply_impact(impact.body, impact_law());
    }
  }
  std::vector<StereoBallEstimate> out;
  for (const Track& t : tracks) {
    if (t.status != Status::kTracked) continue;
    const BallisticState s = t.filter.peek(t_s);
    StereoBallEstimate e;
    e.id = t.id;
    e.t_s = std::max(t_s, s.t_s);
    e.position_m = s.position();
    e.velocity_m_s = s.velocity();
    e.position_covariance_m2 = s.position_covariance();
    e.seen_last_field = t.seen_last_field;
    out.push_back(e);
  }
  return out;
}

}  // namespace vigil
