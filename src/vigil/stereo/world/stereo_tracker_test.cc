#include "vigil/stereo/world/stereo_tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace vigil {
namespace {

PinholeCamera camera_at(const std::string& name, const Eigen::Vector3d& position) {
  PinholeCamera c;
  c.name = name;
  c.width_px = 640;
  c.height_px = 512;
  c.K << 550, 0, 320, 0, 550, 256, 0, 0, 1;
  const Eigen::Vector3d target(0, 0, 1.2);
  const Eigen::Vector3d z = (target - position).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  c.R.row(0) = x.transpose();
  c.R.row(1) = y.transpose();
  c.R.row(2) = z.transpose();
  c.t = -c.R * position;
  return c;
}

// A dark image with a filled white disc where the ball projects (its image
// radius from the depth), as a thresholded camera would see a lit ball.
std::vector<std::uint8_t> draw(const PinholeCamera& c, const Eigen::Vector3d& ball, double radius_m) {
  std::vector<std::uint8_t> img(static_cast<std::size_t>(c.width_px * c.height_px), 10);
  const auto px = c.project(ball);
  if (!px) return img;
  const double r = radius_m * c.focal_px() / c.to_camera(ball).z();
  for (int y = std::max(0, int(px->y() - r - 2)); y < std::min(c.height_px, int(px->y() + r + 2)); ++y)
    for (int x = std::max(0, int(px->x() - r - 2)); x < std::min(c.width_px, int(px->x() + r + 2)); ++x)
      if (std::hypot(x - px->x(), y - px->y()) <= r) img[static_cast<std::size_t>(y * c.width_px + x)] = 230;
  return img;
}

// Draws the ball at p into every camera of the rig and runs one field.
FieldReport process_drawn(StereoTracker& tracker, const CameraRig& rig, double t, const Eigen::Vector3d& p,
                          double radius_m) {
  std::vector<std::vector<std::uint8_t>> images;
  std::vector<ImageView> views;
  for (const PinholeCamera& c : rig.cameras()) images.push_back(draw(c, p, radius_m));
  for (auto& img : images) views.push_back({img.data(), 640, 512, 640});
  return tracker.process(t, views);
}

Eigen::Vector3d flight(double t) {
  const Eigen::Vector3d p0(-0.2, 0.05, 0.8), v0(0.4, 0.0, 4.5);
  return p0 + v0 * t + 0.5 * t * t * Eigen::Vector3d(0, 0, -9.81);
}

TEST(StereoTracker, AcquiresTracksAndExtrapolatesAFlyingBall) {
  const CameraRig rig({camera_at("left", {-0.8, -2.5, 1.3}), camera_at("right", {0.8, -2.5, 1.3})});
  StereoTrackerOptions o;
  o.expected_balls = 1;
  StereoTracker tracker(rig, o);
  int first_output_field = -1;
  long window_pixels_tracked = 0, fields_tracked = 0;
  for (int k = 0; k < 40; ++k) {
    const double t = k / 60.0;
    std::vector<std::vector<std::uint8_t>> images;
    std::vector<ImageView> views;
    for (const PinholeCamera& c : rig.cameras()) images.push_back(draw(c, flight(t), o.ball_radius_m));
    for (std::size_t i = 0; i < images.size(); ++i)
      views.push_back({images[i].data(), 640, 512, 640});
    const FieldReport r = tracker.process(t, views);
    if (r.tracked == 1 && first_output_field < 0) first_output_field = k;
    if (k >= 10) {
      window_pixels_tracked += r.window_pixels;
      ++fields_tracked;
      EXPECT_EQ(r.searched, 0) << k;  // the one expected ball is tracked: no search
    }
  }
  EXPECT_EQ(first_output_field, o.confirm_fields - 1);
  // Windows read a small part of the two images.
  EXPECT_LT(window_pixels_tracked / fields_tracked, 2 * 640 * 512 / 20);
  // The state at any time is the ballistic extrapolation, a few ms ahead.
  const double t_last = 39 / 60.0;
  for (double ahead : {0.0, 0.005, 0.02}) {
    const std::vector<StereoBallEstimate> balls = tracker.state_at(t_last + ahead);
    ASSERT_EQ(balls.size(), 1u);
    EXPECT_LT((balls[0].position_m - flight(t_last + ahead)).norm(), 0.004) << ahead;
    EXPECT_GT(balls[0].sigma_m(), 0.0);
  }
  // A field from the past is counted and ignored.
  std::vector<std::uint8_t> dark(640 * 512, 10);
  const ImageView views[2] = {{dark.data(), 640, 512, 640}, {dark.data(), 640, 512, 640}};
  const FieldReport late = tracker.process(0.1, views);
  EXPECT_EQ(tracker.fields_out_of_order(), 1);
  EXPECT_EQ(late.windows, 0);
}

TEST(StereoTracker, ReportedImpactsChangeThePredictionFromTheirTime) {
  const CameraRig rig({camera_at("left", {-0.8, -2.5, 1.3}), camera_at("right", {0.8, -2.5, 1.3})});
  StereoTrackerOptions o;
  StereoTracker tracker(rig, o);
  for (int k = 0; k < 20; ++k) {
    const double t = k / 60.0;
    process_drawn(tracker, rig, t, flight(t), o.ball_radius_m);
  }
  const double t_hit = 19 / 60.0 + 0.004;
  const auto before = tracker.state_at(t_hit + 0.01);
  ASSERT_EQ(before.size(), 1u);
  // A paddle moving up at 2 m/s meets the ball (its position is the ball's).
  tracker.report_impact({t_hit, StrikingBody{flight(t_hit), Eigen::Vector3d(0, 0, 2.0)}});
  const auto early = tracker.state_at(t_hit - 0.001);
  const auto after = tracker.state_at(t_hit + 0.01);
  ASSERT_EQ(after.size(), 1u);
  EXPECT_LT((early[0].position_m - flight(t_hit - 0.001)).norm(), 0.004);  // not yet hit
  // The ball was rising slower than the paddle: it is pushed upwards.
  EXPECT_GT(after[0].velocity_m_s.z(), before[0].velocity_m_s.z() + 0.5);
}

// A juggler's hand: the ball is thrown from rest, caught (stopped within a
// field, as the recorded catches are), carried slowly sideways, held still,
// and thrown again.
Eigen::Vector3d hand_juggle(double t) {
  const Eigen::Vector3d g(0, 0, -9.81);
  const Eigen::Vector3d rest(-0.1, 0.05, 0.9), v_throw(0.3, 0.0, 3.5);
  const double t_throw = 0.3, t_flight = 2.0 * v_throw.z() / 9.81;  // caught at the height thrown from
  const Eigen::Vector3d catch_at = rest + v_throw * t_flight + 0.5 * t_flight * t_flight * g;
  const double t_catch = t_throw + t_flight, t_carried = t_catch + 0.6;
  const Eigen::Vector3d carry_v(-0.35, 0.0, 0.05);  // carried back, slowly
  if (t < t_throw) return rest;
  if (t < t_catch) return rest + v_throw * (t - t_throw) + 0.5 * (t - t_throw) * (t - t_throw) * g;
  if (t < t_carried) {
    const double s = t - t_catch;  // eased in and out: the hand accelerates the ball
    const double u = s / 0.6, ease = u * u * (3.0 - 2.0 * u);
    return catch_at + carry_v * 0.6 * ease;
  }
  const Eigen::Vector3d held = catch_at + carry_v * 0.6;
  const double t_second = t_carried + 0.3;
  if (t < t_second) return held;
  // The second throw: the hand accelerates the ball for 0.1 s, then lets go.
  const Eigen::Vector3d a = v_throw / 0.1;
  if (t < t_second + 0.1) return held + 0.5 * (t - t_second) * (t - t_second) * a;
  const double s = t - t_second - 0.1;
  return held + 0.005 * a + v_throw * s + 0.5 * s * s * g;
}

std::vector<int> ids_seen_juggling(const StereoTrackerOptions& o, double* worst_error_m, int* unmeasured) {
  const CameraRig rig({camera_at("left", {-0.8, -2.5, 1.3}), camera_at("right", {0.8, -2.5, 1.3})});
  StereoTracker tracker(rig, o);
  std::vector<int> ids;
  *worst_error_m = 0.0;
  *unmeasured = 0;
  for (int k = 0; k < 140; ++k) {
    const double t = k / 60.0;
    process_drawn(tracker, rig, t, hand_juggle(t), o.ball_radius_m);
    const auto balls = tracker.state_at(t);
    if (k >= 10 && balls.size() != 1) ids.push_back(-1);  // no output (or two) while the ball is in view
    for (const StereoBallEstimate& b : balls) {
      if (k >= 10 && !b.seen_last_field) ++*unmeasured;
      if (ids.empty() || ids.back() != b.id) ids.push_back(b.id);
      if (k >= 10) *worst_error_m = std::max(*worst_error_m, (b.position_m - hand_juggle(t)).norm());
    }
  }
  return ids;
}

TEST(StereoTracker, ABallCaughtCarriedHeldAndThrownAgainKeepsItsIdentity) {
  StereoTrackerOptions o;
  o.expected_balls = 1;
  double worst_m = 0.0;
  int unmeasured = 0;
  const std::vector<int> ids = ids_seen_juggling(o, &worst_m, &unmeasured);
  ASSERT_FALSE(ids.empty());
  EXPECT_EQ(ids.size(), 1u) << "ids changed or the ball went untracked";
  EXPECT_GT(ids.front(), 0);
  EXPECT_LT(worst_m, 0.008);
  EXPECT_LE(unmeasured, 2);
  // The ballistic observer alone, for comparison. It used to fail in the
  // hand; with the low process noise (0.1 m/s^2) the catch fails its gate
  // at once and the impact detection resets the velocity, so on these
  // clean images it now keeps the ball too (worst 2.0 mm, the held mode
  // 2.6 mm; with 0.5 m/s^2 and no manoeuvre retry it was 17 mm off). The
  // comparison is printed, not asserted.
  o.flight.held.enabled = false;
  o.manoeuvre_velocity_sigma_m_s = 0.0;
  double worst_without_m = 0.0;
  int unmeasured_without = 0;
  const std::vector<int> without = ids_seen_juggling(o, &worst_without_m, &unmeasured_without);
  std::printf("held mode: %zu ids, worst %.1f mm, %d unmeasured; without: %zu ids, worst %.1f mm, %d unmeasured\n",
              ids.size(), 1e3 * worst_m, unmeasured, without.size(), 1e3 * worst_without_m, unmeasured_without);
  EXPECT_FALSE(without.empty());
}

// A ball dropped 0.9 m into a hand that stops it dead, seen at 30 Hz: by
// the next field the flight's prediction has fallen 140 mm (30 px) below the
// hand. The windows, sized for the flight models first, miss it, and the
// wide look places them again for the whole mixture. That does not find
// this ball either: the hand model inherits the falling velocity, so no
// model predicts a dead stop, and the windows grown after the failures find
// it two fields later, as the whole mixture's windows did before. What
// this shows: the wide look runs only after a failed window, never for a
// ball that flies as predicted, and keeps the catch as it was.
TEST(StereoTracker, TheWideLookRunsOnlyAfterAFailedWindowAndKeepsACatch) {
  const CameraRig rig({camera_at("left", {-0.8, -2.5, 1.3}), camera_at("right", {0.8, -2.5, 1.3})});
  constexpr double kFieldHz = 30.0;
  const Eigen::Vector3d top(0.05, 0.0, 1.8), hand(0.05, 0.0, 0.9);
  const double fall_s = std::sqrt(2.0 * 0.9 / 9.81);
  // Caught just after a field.
  const double t_catch = std::ceil((0.3 + fall_s) * kFieldHz) / kFieldHz + 0.001, t_drop = t_catch - fall_s;
  auto truth = [&](double t) -> Eigen::Vector3d {
    if (t < t_drop) return top;
    if (t >= t_catch) return hand;
    return top - Eigen::Vector3d(0, 0, 0.5 * 9.81 * (t - t_drop) * (t - t_drop));
  };
  const int first_after = static_cast<int>(std::ceil(t_catch * kFieldHz));
  std::vector<int> first_measured;
  for (const bool wide_look : {true, false}) {
    SCOPED_TRACE(wide_look);
    StereoTrackerOptions o;
    o.expected_balls = 1;
    o.wide_look = wide_look;
    StereoTracker tracker(rig, o);
    int wide_looks = 0, wide_looks_before_catch = 0, measured_again = -1;
    for (int k = 0; k <= first_after + 6; ++k) {
      const double t = k / kFieldHz;
      const FieldReport r = process_drawn(tracker, rig, t, truth(t), o.ball_radius_m);
      wide_looks += r.wide_looks;
      if (t < t_catch) wide_looks_before_catch += r.wide_looks;
      if (k < 3) continue;  // acquisition
      const auto balls = tracker.state_at(t);
      ASSERT_EQ(balls.size(), 1u) << "field " << k;
      EXPECT_EQ(balls[0].id, 1);
      if (k >= first_after && measured_again < 0 && balls[0].seen_last_field) measured_again = k - first_after;
    }
    EXPECT_EQ(wide_looks > 0, wide_look);
    EXPECT_EQ(wide_looks_before_catch, 0);  // a ball that flies as predicted is found the first time
    first_measured.push_back(measured_again);
    const auto balls = tracker.state_at((first_after + 6) / kFieldHz);
    ASSERT_EQ(balls.size(), 1u);
    EXPECT_LT((balls[0].position_m - hand).norm(), 0.005);
  }
  EXPECT_GE(first_measured[0], 0);
  EXPECT_LE(first_measured[0], 2);
  EXPECT_EQ(first_measured[0], first_measured[1]);
}

// An unreported change of velocity along one camera's line of sight (a
// glancing touch): that camera still sees the ball where it expects it, the
// other does not. The manoeuvre retry widens the velocity and keeps both;
// without it the one camera left holds the image while the depth drifts.
double kicked_flight_error_m(double manoeuvre_sigma_m_s, int* manoeuvres, int* undone) {
  const CameraRig rig({camera_at("left", {-0.8, -2.5, 1.3}), camera_at("right", {0.8, -2.5, 1.3})});
  StereoTrackerOptions o;
  o.expected_balls = 1;
  o.flight.accel_sigma_m_s2 = 0.05;
  o.manoeuvre_velocity_sigma_m_s = manoeuvre_sigma_m_s;
  StereoTracker tracker(rig, o);
  const double t_kick = 20 / 60.0 + 0.008;
  const Eigen::Vector3d kick = 0.5 * (flight(t_kick) - Eigen::Vector3d(-0.8, -2.5, 1.3)).normalized();
  auto truth = [&](double t) { return t < t_kick ? flight(t) : Eigen::Vector3d(flight(t) + kick * (t - t_kick)); };
  double worst = 0.0;
  *manoeuvres = 0;
  *undone = 0;
  for (int k = 0; k < 36; ++k) {
    const double t = k / 60.0;
    const FieldReport r = process_drawn(tracker, rig, t, truth(t), o.ball_radius_m);
    *manoeuvres += r.manoeuvres;
    *undone += r.manoeuvres_undone;
    if (k > 22) {
      const std::vector<StereoBallEstimate> balls = tracker.state_at(t);
      if (balls.size() != 1) return 1.0;
      worst = std::max(worst, (balls[0].position_m - truth(t)).norm());
    }
  }
  return worst;
}

TEST(StereoTracker, ManoeuvreRetryKeepsBothCamerasThroughAnUnmodelledKick) {
  int with_retries = 0, without_retries = 0, undone = 0, undone_without = 0;
  const double with = kicked_flight_error_m(0.5, &with_retries, &undone);
  const double without = kicked_flight_error_m(0.0, &without_retries, &undone_without);
  std::printf("kicked flight: worst error %.2f mm with the retry (%d), %.2f mm without\n", with * 1e3,
              with_retries, without * 1e3);
  EXPECT_GE(with_retries, 1);
  // A real kick persists: a retry the next field undoes (the kick's first
  // field is explained either way) is made again, and one is kept.
  EXPECT_GE(with_retries - undone, 1);
  EXPECT_EQ(without_retries, 0);
  EXPECT_LT(with, 0.004);
  EXPECT_GT(without, 2.0 * with);
}

// One field in which one camera's centroid is off (a glint merged with the
// ball's image, the other ball beside it in a crossing): the manoeuvre retry
// explains it with a widened velocity, as it would a real kick, but the
// next field shows the old velocity was right, and the one-camera update
// kept as the rival takes over. What the flight taught about the velocity
// survives: the final velocity error is that of a flight without the
// outlier, not that of a velocity widened by the retry.
struct OutlierRun {
  int manoeuvres = 0, undone = 0;
  double velocity_error_m_s = 1.0, position_error_m = 1.0;
};
OutlierRun flight_with_one_outlier(bool outlier) {
  const CameraRig rig({camera_at("left", {-0.8, -2.5, 1.3}), camera_at("right", {0.8, -2.5, 1.3})});
  StereoTrackerOptions o;
  o.expected_balls = 1;
  o.flight.accel_sigma_m_s2 = 0.01;
  StereoTracker tracker(rig, o);
  OutlierRun run;
  const int outlier_field = 18, fields = 30;
  for (int k = 0; k < fields; ++k) {
    const double t = k / 60.0;
    std::vector<std::vector<std::uint8_t>> images;
    std::vector<ImageView> views;
    for (const PinholeCamera& c : rig.cameras()) images.push_back(draw(c, flight(t), o.ball_radius_m));
    if (outlier && k == outlier_field) {  // the right camera's image 2.5 px to the side
      std::vector<std::uint8_t>& img = images[1];
      const std::vector<std::uint8_t> copy = img;
      for (int y = 0; y < 512; ++y)
        for (int x = 0; x < 640; ++x) {
          const int from = x - 3;
          img[static_cast<std::size_t>(y * 640 + x)] =
              std::max(copy[static_cast<std::size_t>(y * 640 + x)],
                       from >= 0 ? copy[static_cast<std::size_t>(y * 640 + from)] : std::uint8_t{10});
        }
    }
    for (auto& img : images) views.push_back({img.data(), 640, 512, 640});
    const FieldReport r = tracker.process(t, views);
    run.manoeuvres += r.manoeuvres;
    run.undone += r.manoeuvres_undone;
    if (k <= outlier_field) continue;  // in its own field the retry cannot know
    // The worst error after it, as the robot would get it.
    const std::vector<StereoBallEstimate> balls = tracker.state_at(t);
    if (balls.size() != 1) {
      ADD_FAILURE() << balls.size() << " balls at " << t << " s, expected 1";
      return OutlierRun{};
    }
    const Eigen::Vector3d v_true = Eigen::Vector3d(0.4, 0.0, 4.5) + t * Eigen::Vector3d(0, 0, -9.81);
    if (k == outlier_field + 1) run.velocity_error_m_s = run.position_error_m = 0.0;
    run.velocity_error_m_s = std::max(run.velocity_error_m_s, (balls[0].velocity_m_s - v_true).norm());
    run.position_error_m = std::max(run.position_error_m, (balls[0].position_m - flight(t)).norm());
  }
  return run;
}

TEST(StereoTracker, AnOutlierInOneCameraDoesNotUndoTheFlightsVelocity) {
  const OutlierRun clean = flight_with_one_outlier(false);
  const OutlierRun glint = flight_with_one_outlier(true);
  std::printf("one-field outlier: %d retries, %d undone; velocity error %.4f m/s (clean flight %.4f), "
              "position %.2f mm (%.2f)\n",
              glint.manoeuvres, glint.undone, glint.velocity_error_m_s, clean.velocity_error_m_s,
              1e3 * glint.position_error_m, 1e3 * clean.position_error_m);
  EXPECT_EQ(clean.manoeuvres, 0);
  EXPECT_GE(glint.manoeuvres, 1);
  EXPECT_EQ(glint.undone, glint.manoeuvres);
  EXPECT_LT(glint.velocity_error_m_s, 1.5 * clean.velocity_error_m_s + 0.005);
  EXPECT_LT(glint.position_error_m, 1.5 * clean.position_error_m + 0.0005);
}

// A throw above the view (the `high` scenario's flights): the ball leaves
// through the top border, flies unseen and comes back through it. Hands are
// in view, so a ball cut by the border is in flight: while it crosses the
// border unmeasured the held model must not switch in. It used to, for the
// fields the ball was cut but its centre still in the image, and the held
// model's 25 m/s^2 (31 mm a field) leaked into the ballistic model's
// velocity through the mixing: the ball came back with an uncertainty of
// 35-60 mm, whose window (on the 1280 x 1024 renders) was read subsampled
// 4-5x, and its cut image failed the window's tests.
TEST(StereoTracker, ABallCrossingTheImageBorderUnmeasuredStaysInFlight) {
  const CameraRig rig({camera_at("left", {-0.8, -2.5, 1.3}), camera_at("right", {0.8, -2.5, 1.3})});
  StereoTrackerOptions o;
  o.expected_balls = 1;
  StereoTracker tracker(rig, o);
  auto truth = [](double t) {
    return Eigen::Vector3d(Eigen::Vector3d(-0.1, 0.0, 0.8) + Eigen::Vector3d(0.1, 0.0, 5.72) * t +
                           0.5 * t * t * Eigen::Vector3d(0, 0, -9.81));
  };
  auto wholly_in_view = [&](const Eigen::Vector3d& p) {
    for (const PinholeCamera& c : rig.cameras()) {
      const auto px = c.project(p);
      if (px && c.in_image(*px, o.ball_radius_m * c.focal_px() / c.to_camera(p).z() + 1.0)) return true;
    }
    return false;
  };
  bool was_out = false, came_back = false;
  double worst_sigma_m = 0.0;
  for (int k = 0; k < 80 && !came_back; ++k) {
    const double t = k / 60.0;
    std::vector<std::vector<std::uint8_t>> images;
    std::vector<ImageView> views;
    for (const PinholeCamera& c : rig.cameras()) images.push_back(draw(c, truth(t), o.ball_radius_m));
    for (auto& img : images) views.push_back({img.data(), 640, 512, 640});
    // The prediction the windows are placed and sized from.
    const std::vector<StereoBallEstimate> predicted = tracker.state_at(t);
    const FieldReport r = tracker.process(t, views);
    const bool in_view = wholly_in_view(truth(t));
    if (!in_view) {
      was_out = true;
      // Largest just before the ball is measured again.
      if (predicted.size() == 1) worst_sigma_m = std::max(worst_sigma_m, predicted[0].sigma_m());
      continue;
    }
    if (!was_out) continue;
    // The first field the ball is back in view.
    came_back = true;
    std::printf("back in view at %.3f s: worst prediction sigma while out %.1f mm\n", t, 1e3 * worst_sigma_m);
    // 0.25 s unseen in flight: 13 mm (with the held model leaking into the
    // flight, 41 mm).
    EXPECT_LT(worst_sigma_m, 0.02);
    const std::vector<StereoBallEstimate> balls = tracker.state_at(t);
    ASSERT_EQ(balls.size(), 1u);
    EXPECT_TRUE(balls[0].seen_last_field);
    EXPECT_LT((balls[0].position_m - truth(t)).norm(), 0.005);
    for (const WindowRecord& w : r.window_records) {
      if (w.window.rect.empty()) continue;
      EXPECT_EQ(w.window.step, 1) << "camera " << w.camera;
      EXPECT_LT(w.window.rect.x1 - w.window.rect.x0, 120) << "camera " << w.camera;
    }
  }
  EXPECT_TRUE(was_out);
  EXPECT_TRUE(came_back);
}

TEST(StereoTracker, ABallLeavingTheViewIsMeasuredFromItsCutImage) {
  // The flight above leaves through the top of both images: the fields in
  // which the border cuts the ball measure it from its visible part
  // (edge_cut_ball) with edge_cut_leaving, and not without it.
  const CameraRig rig({camera_at("left", {-0.8, -2.5, 1.3}), camera_at("right", {0.8, -2.5, 1.3})});
  auto truth = [](double t) {
    return Eigen::Vector3d(Eigen::Vector3d(-0.1, 0.0, 0.8) + Eigen::Vector3d(0.1, 0.0, 5.72) * t +
                           0.5 * t * t * Eigen::Vector3d(0, 0, -9.81));
  };
  auto leaving_cuts = [&](bool leaving, double* worst_error_m) {
    StereoTrackerOptions o;
    o.expected_balls = 1;
    o.edge_cut_leaving = leaving;
    StereoTracker tracker(rig, o);
    int cuts = 0;
    *worst_error_m = 0.0;
    for (int k = 0; k < 60; ++k) {
      const double t = k / 60.0;
      const FieldReport r = process_drawn(tracker, rig, t, truth(t), o.ball_radius_m);
      const bool rising = 5.72 - 9.81 * t > 0.0;
      if (!rising) break;
      for (const WindowRecord& w : r.window_records) {
        if (!w.edge_cut || !w.used) continue;
        ++cuts;
        const std::vector<StereoBallEstimate> balls = tracker.state_at(t);
        if (balls.size() == 1)
          *worst_error_m = std::max(*worst_error_m, (balls[0].position_m - truth(t)).norm());
      }
    }
    return cuts;
  };
  double worst_m = 0.0, unused_m = 0.0;
  EXPECT_GE(leaving_cuts(true, &worst_m), 2);
  EXPECT_LT(worst_m, 0.003);
  EXPECT_EQ(leaving_cuts(false, &unused_m), 0);
}

TEST(StereoTracker, RejectsBadOptionsAndRigs) {
  StereoTrackerOptions o;
  o.ball_radius_m = -1;
  const CameraRig rig({camera_at("left", {-0.8, -2.5, 1.3}), camera_at("right", {0.8, -2.5, 1.3})});
  EXPECT_THROW(StereoTracker(rig, o), std::invalid_argument);
  o = StereoTrackerOptions{};
  o.flight.held.mean_held_s = 0.0;
  EXPECT_THROW(StereoTracker(rig, o), std::invalid_argument);
  EXPECT_THROW(StereoTracker(CameraRig({camera_at("one", {0, -2.5, 1.3})}), StereoTrackerOptions{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace vigil
