#include "vigil/stereo/attention/window_manager.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <random>
#include <regex>

#include "vigil/stereo/attention/full_frame_search.h"
#include "vigil/stereo/attention/test_scene.h"

namespace vigil {
namespace {

using attention_testing::TestImage;

WindowRequest request(int id, double x, double y, double sigma_px, double radius_px = 10.0) {
  WindowRequest q;
  q.ball_id = id;
  q.predicted_px = Eigen::Vector2d(x, y);
  q.covariance_px2 = Eigen::Matrix2d::Identity() * sigma_px * sigma_px;
  q.ball_radius_px = radius_px;
  return q;
}

Eigen::Matrix2d rotated_covariance(double sx, double sy, double angle) {
  Eigen::Matrix2d r;
  r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  return r * Eigen::Vector2d(sx * sx, sy * sy).asDiagonal() * r.transpose();
}

TEST(WindowManager, HalfSizeIsTheErrorBoundPlusTheBall) {
  const WindowManager wm;
  WindowRequest q = request(0, 300, 200, 1.0, 12.0);
  q.covariance_px2 = rotated_covariance(6.0, 2.0, 0.5);
  const Eigen::Vector2d h = wm.half_size_px(q);
  EXPECT_NEAR(h.x(), 3.0 * std::sqrt(q.covariance_px2(0, 0)) + 12.0, 1e-12);
  EXPECT_NEAR(h.y(), 3.0 * std::sqrt(q.covariance_px2(1, 1)) + 12.0, 1e-12);

  // The window holds the whole 3-sigma ellipse of the centre, with the ball's
  // radius around every point of it.
  const Window w = wm.place(std::span(&q, 1), 640, 480)[0];
  const Eigen::Matrix2d l = q.covariance_px2.llt().matrixL();
  for (double t = 0; t < 2 * std::numbers::pi; t += 0.01) {
    const Eigen::Vector2d p = q.predicted_px + 3.0 * l * Eigen::Vector2d(std::cos(t), std::sin(t));
    EXPECT_GE(p.x() - 12.0, w.rect.x0 - 0.5);
    EXPECT_LE(p.x() + 12.0, w.rect.x1 - 0.5);
    EXPECT_GE(p.y() - 12.0, w.rect.y0 - 0.5);
    EXPECT_LE(p.y() + 12.0, w.rect.y1 - 0.5);
  }
  // ... with fewer pixels than the square of the largest eigenvalue.
  const double square = 2 * (3.0 * 6.0 + 12.0);
  EXPECT_LT(w.rect.area(), square * square);

  // A blur adds half its length along its direction.
  q.blur_px = 20.0;
  q.blur_direction = Eigen::Vector2d(1.0, 0.0);
  EXPECT_NEAR(wm.half_size_px(q).x(), h.x() + 10.0, 1e-12);
  EXPECT_NEAR(wm.half_size_px(q).y(), h.y(), 1e-12);
  q.blur_direction = Eigen::Vector2d::Zero();  // unknown: both axes
  EXPECT_NEAR(wm.half_size_px(q).y(), h.y() + 10.0, 1e-12);
}

TEST(WindowManager, GrowsAfterFailuresAndClamps) {
  WindowOptions o;
  o.growth_per_failure = 1.5;
  o.max_growth_failures = 3;
  o.max_half_size_px = 100;
  const WindowManager wm(o);
  WindowRequest q = request(0, 300, 200, 4.0, 10.0);
  const double h0 = wm.half_size_px(q).x();
  for (int f = 0; f <= 6; ++f) {
    q.consecutive_failures = f;
    EXPECT_NEAR(wm.half_size_px(q).x(), h0 * std::pow(1.5, std::min(f, 3)), 1e-9);
  }
  q = request(0, 300, 200, 60.0, 10.0);
  const Window w = wm.place(std::span(&q, 1), 640, 480)[0];
  EXPECT_TRUE(w.clamped);
  EXPECT_EQ(w.rect.width(), 201);
  q = request(0, 300, 200, 0.1, 2.0);  // tiny: the minimum keeps a dark margin
  EXPECT_EQ(wm.place(std::span(&q, 1), 640, 480)[0].rect.width(), 2 * 8 + 1);
}

TEST(WindowManager, StepIsTheSmallestWithinTheBudget) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> side(1, 700);
  auto samples = [](int w, int h, int s) { return long((w + s - 1) / s) * ((h + s - 1) / s); };
  for (int t = 0; t < 2000; ++t) {
    const int w = side(rng), h = side(rng);
    const long budget = 16 + rng() % 5000;
    const int s = WindowManager::step_for_budget(w, h, budget);
    ASSERT_LE(samples(w, h, s), budget) << w << "x" << h << " budget " << budget;
    if (s > 1) {
      ASSERT_GT(samples(w, h, s - 1), budget) << w << "x" << h << " budget " << budget;
    }
  }
  EXPECT_EQ(WindowManager::step_for_budget(30, 40, 1200), 1);  // the paper's window
  EXPECT_EQ(WindowManager::step_for_budget(31, 40, 1200), 2);

  // What measure reads stays within the budget, also for clipped windows.
  WindowOptions o;
  o.pixel_budget = 1200;
  const WindowManager wm(o);
  TestImage img(640, 480, 0);
  for (double sigma : {1.0, 5.0, 12.0, 30.0, 50.0}) {
    for (double x : {320.0, 5.0}) {
      const WindowRequest q = request(0, x, 240, sigma);
      const std::vector<Window> w = wm.place(std::span(&q, 1), 640, 480);
      const WindowMeasurement m = wm.measure(img.view(), w)[0];
      EXPECT_LE(m.moments.pixels_examined, 1200);
      EXPECT_EQ(m.moments.step, w[0].step);
      EXPECT_EQ(w[0].step, WindowManager::step_for_budget(w[0].rect.width(), w[0].rect.height(), 1200));
    }
  }
}

TEST(WindowManager, WindowOutsideTheImageIsNotMeasured) {
  const WindowManager wm;
  TestImage img(640, 480, 255);  // everything bright: any read would show
  const WindowRequest far = request(7, -300, 100, 5.0);
  const std::vector<Window> w = wm.place(std::span(&far, 1), 640, 480);
  EXPECT_FALSE(w[0].predicted_in_frame);
  EXPECT_TRUE(w[0].rect.empty());
  EXPECT_FALSE(w[0].unclipped.empty());
  const WindowMeasurement m = wm.measure(img.view(), w)[0];
  EXPECT_EQ(m.ball_id, 7);
  EXPECT_TRUE(m.out_of_frame);
  EXPECT_EQ(m.verdict, WindowVerdict::kEmpty);
  EXPECT_EQ(m.moments.pixels_examined, 0);

  // Beside the frame but overlapping it: clipped, read, not "in frame".
  const WindowRequest near = request(8, -10, 100, 10.0);
  const Window w2 = wm.place(std::span(&near, 1), 640, 480)[0];
  EXPECT_FALSE(w2.predicted_in_frame);
  EXPECT_EQ(w2.rect.x0, 0);
  EXPECT_FALSE(wm.measure_one(img.view(), w2).out_of_frame);

  // No usable prediction.
  WindowRequest nan = request(9, std::nan(""), 100, 5.0);
  EXPECT_TRUE(wm.place(std::span(&nan, 1), 640, 480)[0].rect.empty());
}

// Section 3.1.5: the smaller (better tracked) window owns the overlap; the
// larger one measures its own ball without the other's pixels.
TEST(WindowManager, SmallerWindowHasPriorityAndIsExcisedFromTheLarger) {
  std::mt19937 rng(5);
  TestImage img(640, 480);
  attention_testing::fill_noise(img, 25.0, 7.0, rng);
  attention_testing::render_ball(img, 200.0, 200.0, 10.0);
  attention_testing::render_ball(img, 247.0, 206.0, 10.0);
  const std::vector<WindowRequest> q{request(1, 229, 203, 10.0), request(0, 200.4, 199.8, 1.0)};
  const WindowManager wm;
  const std::vector<Window> w = wm.place(q, 640, 480);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0].ball_id, 1);
  EXPECT_EQ(w[1].priority, 0);
  EXPECT_EQ(w[0].priority, 1);
  ASSERT_TRUE(w[0].rect.overlaps(w[1].rect));
  ASSERT_EQ(w[0].excised.size(), 1u);
  EXPECT_TRUE(w[1].excised.empty());
  const PixelRect shared = w[0].rect.intersect(w[1].rect);
  EXPECT_EQ(w[0].excised[0].x0, shared.x0);
  EXPECT_EQ(w[0].excised[0].x1, shared.x1);

  const std::vector<WindowMeasurement> m = wm.measure(img.view(), w);
  ASSERT_EQ(m[1].verdict, WindowVerdict::kValid) << to_string(m[1].verdict);
  ASSERT_EQ(m[0].verdict, WindowVerdict::kValid) << to_string(m[0].verdict);
  EXPECT_NEAR(m[1].centroid_px.x(), 200.0, 0.2);
  EXPECT_NEAR(m[0].centroid_px.x(), 247.0, 0.2);
  EXPECT_NEAR(m[0].centroid_px.y(), 206.0, 0.2);
  // Without the excision the large window holds both balls: not a ball.
  Window unexcised = w[0];
  unexcised.excised.clear();
  EXPECT_EQ(wm.measure_one(img.view(), unexcised).verdict, WindowVerdict::kNotABall);
}

// The paper's reported failure (section 3.1.5): ball A has left the frame,
// its window still covers in-view ball B near the edge, and A's window is the
// smaller one. Ranked by size alone A wins, captures B's pixels and B's own
// window sees nothing: A now tracks B. Ranked in-frame first, B keeps its
// ball and A's window is empty, as it should be.
TEST(WindowManager, OutOfFrameBallDoesNotStealAnInViewBall) {
  std::mt19937 rng(6);
  TestImage img(640, 480);
  attention_testing::fill_noise(img, 25.0, 7.0, rng);
  const double bx = 615.0, by = 240.0, r = 10.0;
  attention_testing::render_ball(img, bx, by, r);
  // B: in view, its window enlarged by a recent overlap. A: predicted beyond
  // the right edge with a smaller window that still covers B.
  const std::vector<WindowRequest> q{request(/*B*/ 0, bx + 1.0, by - 1.0, 15.0, r),
                                     request(/*A*/ 1, 648.0, 238.0, 12.0, r)};

  WindowOptions paper;
  paper.in_frame_first = false;
  const WindowManager paper_wm(paper);
  const std::vector<Window> wp = paper_wm.place(q, 640, 480);
  ASSERT_LT(wp[1].unclipped.area(), wp[0].unclipped.area());
  ASSERT_EQ(wp[1].priority, 0);
  const std::vector<WindowMeasurement> mp = paper_wm.measure(img.view(), wp);
  EXPECT_EQ(mp[1].verdict, WindowVerdict::kValid);  // A "sees" B's ball...
  EXPECT_NEAR(mp[1].centroid_px.x(), bx, 0.3);
  EXPECT_NE(mp[0].verdict, WindowVerdict::kValid);  // ... and B has lost it

  const WindowManager wm;  // in frame first
  const std::vector<Window> w = wm.place(q, 640, 480);
  EXPECT_TRUE(w[0].predicted_in_frame);
  EXPECT_FALSE(w[1].predicted_in_frame);
  EXPECT_EQ(w[0].priority, 0);
  const std::vector<WindowMeasurement> m = wm.measure(img.view(), w);
  ASSERT_EQ(m[0].verdict, WindowVerdict::kValid) << to_string(m[0].verdict);
  EXPECT_NEAR(m[0].centroid_px.x(), bx, 0.3);
  EXPECT_NEAR(m[0].centroid_px.y(), by, 0.3);
  EXPECT_EQ(m[1].verdict, WindowVerdict::kEmpty);
  EXPECT_EQ(m[1].moments.bright_samples, 0);
}

// The guarantee of section 4: a prediction error within the noise model
// (here: inside the n-sigma ellipse of the covariance) leaves the whole ball
// in the window, which then measures it, at any window size.
TEST(WindowManager, FindsTheBallForAnyErrorWithinTheModel) {
  std::mt19937 rng(8);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const WindowManager wm;
  int tried = 0;
  while (tried < 150) {
    const double sigma_major = 1.0 + 20.0 * u(rng);
    const Eigen::Matrix2d p = rotated_covariance(sigma_major, sigma_major * (0.3 + 0.7 * u(rng)), 3.0 * u(rng));
    const Eigen::Vector2d e = p.llt().matrixL() * Eigen::Vector2d(gauss(rng), gauss(rng));
    if (e.dot(p.inverse() * e) > 9.0) continue;  // outside the model
    ++tried;
    TestImage img(400, 400);
    attention_testing::fill_noise(img, 25.0, 7.0, rng);
    const Eigen::Vector2d truth(200 + 5 * u(rng), 200 + 5 * u(rng));
    const double r = 8.0 + 6.0 * u(rng);
    attention_testing::render_ball(img, truth.x(), truth.y(), r);
    WindowRequest q = request(0, truth.x() + e.x(), truth.y() + e.y(), 1.0, r);
    q.covariance_px2 = p;
    const std::vector<Window> w = wm.place(std::span(&q, 1), 400, 400);
    const WindowMeasurement m = wm.measure(img.view(), w)[0];
    SCOPED_TRACE(::testing::Message() << "sigma " << sigma_major << " step " << w[0].step << " error "
                                      << e.transpose());
    ASSERT_EQ(m.verdict, WindowVerdict::kValid) << to_string(m.verdict);
    EXPECT_LT((m.centroid_px - truth).norm(), 0.25 + 0.25 * w[0].step);
    EXPECT_NEAR(m.covariance_px2(0, 0), std::pow(centroid_sigma_px(m.moments), 2), 1e-12);
  }
}

// A glint inside a large window (after an impact the window is large and the
// robot arm's moving glint lies in it) pulls the whole-window centroid; the
// refocus measures the ball again in its own extent.
TEST(WindowManager, RefocusDropsAGlintInsideTheWindow) {
  std::mt19937 rng(5);
  TestImage img(400, 400);
  attention_testing::fill_noise(img, 14.0, 2.0, rng);
  const Eigen::Vector2d truth(200.3, 199.6);
  const double r = 12.0;
  attention_testing::render_ball(img, truth.x(), truth.y(), r);
  attention_testing::paint_disc(img, truth.x() + 26.0, truth.y() + 22.0, 2.5, 220);
  const WindowRequest q = request(0, truth.x() + 3.0, truth.y() - 2.0, 12.0, r);
  for (const bool refocus : {false, true}) {
    WindowOptions o;
    o.refocus = refocus;
    const WindowManager wm(o);
    const std::vector<Window> w = wm.place(std::span(&q, 1), 400, 400);
    ASSERT_TRUE(w[0].rect.contains(static_cast<int>(truth.x() + 26.0), static_cast<int>(truth.y() + 22.0)));
    const WindowMeasurement m = wm.measure(img.view(), w)[0];
    SCOPED_TRACE(refocus);
    EXPECT_EQ(m.refocused, refocus);
    if (refocus) {
      ASSERT_EQ(m.verdict, WindowVerdict::kValid) << to_string(m.verdict);
      EXPECT_LT((m.centroid_px - truth).norm(), 0.25);
      EXPECT_GT(m.moments.pixels_examined, w[0].rect.area() / (w[0].step * w[0].step));
    } else {
      // The glint's pull: a centroid off by its share of the area, or a
      // shape the ballness test rejects.
      EXPECT_TRUE(m.verdict != WindowVerdict::kValid || (m.centroid_px - truth).norm() > 0.5);
    }
  }
  // A ball alone is measured once in a window read at full resolution; a
  // window read coarsely is refocused at full resolution (see below).
  TestImage clean(400, 400);
  attention_testing::fill_noise(clean, 14.0, 2.0, rng);
  attention_testing::render_ball(clean, truth.x(), truth.y(), r);
  const WindowManager wm;
  const WindowRequest fine = request(0, truth.x() + 3.0, truth.y() - 2.0, 4.0, r);
  const std::vector<Window> w = wm.place(std::span(&fine, 1), 400, 400);
  ASSERT_EQ(w[0].step, 1);
  const WindowMeasurement m = wm.measure(clean.view(), w)[0];
  EXPECT_EQ(m.verdict, WindowVerdict::kValid);
  EXPECT_FALSE(m.refocused);
  const std::vector<Window> wc = wm.place(std::span(&q, 1), 400, 400);
  ASSERT_GT(wc[0].step, 1);
  const WindowMeasurement mc = wm.measure(clean.view(), wc)[0];
  EXPECT_EQ(mc.verdict, WindowVerdict::kValid);
  EXPECT_TRUE(mc.refocused);
  EXPECT_LT((mc.centroid_px - truth).norm(), 0.25);
}

// Specks beside the ball (the mocap render's, about 40 px from a thrown
// ball) in a large window pull its centroid so far that the focus
// rectangle centred on it cuts the ball. The refocus then centres on what
// it saw of the ball and looks once more.
TEST(WindowManager, RefocusRecentresWhenSpecksPullTheFocusOffTheBall) {
  std::mt19937 rng(7);
  TestImage img(400, 400);
  attention_testing::fill_noise(img, 14.0, 2.0, rng);
  const Eigen::Vector2d truth(200.4, 199.7);
  const double r = 12.0;
  attention_testing::render_ball(img, truth.x(), truth.y(), r);
  attention_testing::paint_disc(img, truth.x() - 38.0, truth.y() - 9.0, 3.0, 200);
  attention_testing::paint_disc(img, truth.x() - 37.0, truth.y() + 43.0, 3.0, 200);
  const WindowRequest q = request(0, truth.x() + 4.0, truth.y() + 3.0, 30.0, r);
  const WindowManager wm;
  const std::vector<Window> w = wm.place(std::span(&q, 1), 400, 400);
  ASSERT_GT(w[0].step, 1);
  const WindowMeasurement m = wm.measure(img.view(), w)[0];
  ASSERT_EQ(m.verdict, WindowVerdict::kValid) << to_string(m.verdict);
  EXPECT_TRUE(m.refocused);
  EXPECT_LT((m.centroid_px - truth).norm(), 0.25);
  // A blob that is more than a ball (here two balls touching) stays
  // rejected: recentring does not carve a ball out of it.
  TestImage merged(400, 400);
  attention_testing::fill_noise(merged, 14.0, 2.0, rng);
  attention_testing::render_ball(merged, truth.x(), truth.y(), r);
  attention_testing::render_ball(merged, truth.x() + 2.0 * r, truth.y(), r);
  const WindowMeasurement mm = wm.measure(merged.view(), w)[0];
  EXPECT_NE(mm.verdict, WindowVerdict::kValid) << to_string(mm.verdict);
}

// A speck just beside the ball, inside the ball's own extent (the renders'
// distractors, 2-10 px from a passing ball's rim): the focus holds it too.
// It is a blob apart from the ball, so it is excised and the centroid is
// the ball's; a window read coarsely is refocused at full resolution.
TEST(WindowManager, RefocusExcisesASpeckBesideTheBall) {
  std::mt19937 rng(11);
  const Eigen::Vector2d truth(200.3, 199.6);
  const double r = 16.0;
  for (const bool coarse : {false, true}) {
    SCOPED_TRACE(coarse);
    TestImage img(400, 400);
    attention_testing::fill_noise(img, 14.0, 2.0, rng);
    attention_testing::render_ball(img, truth.x(), truth.y(), r);
    attention_testing::paint_disc(img, truth.x() + 4.0, truth.y() + r + 6.0, 3.0, 200);
    // A far glint makes the first read refocus when the window is fine.
    attention_testing::paint_disc(img, truth.x() - 24.0, truth.y() - 24.0, 2.0, 200);
    const WindowRequest q = request(0, truth.x() + 2.0, truth.y() - 1.0, coarse ? 30.0 : 4.0, r);
    const WindowManager wm;
    const std::vector<Window> w = wm.place(std::span(&q, 1), 400, 400);
    EXPECT_EQ(w[0].step > 1, coarse);
    const WindowMeasurement m = wm.measure(img.view(), w)[0];
    ASSERT_EQ(m.verdict, WindowVerdict::kValid) << to_string(m.verdict);
    EXPECT_TRUE(m.refocused);
    EXPECT_TRUE(m.isolated);
    EXPECT_LT((m.centroid_px - truth).norm(), 0.25);
  }
  // Without the refocus (and so without the isolation) the speck stays in
  // the moments: it pulls the centroid, or the blob fails the shape test.
  TestImage img(400, 400);
  attention_testing::fill_noise(img, 14.0, 2.0, rng);
  attention_testing::render_ball(img, truth.x(), truth.y(), r);
  attention_testing::paint_disc(img, truth.x() + 4.0, truth.y() + r + 6.0, 3.0, 200);
  WindowOptions no_refocus;
  no_refocus.refocus = false;
  const WindowRequest q = request(0, truth.x() + 2.0, truth.y() - 1.0, 4.0, r);
  const WindowManager plain(no_refocus);
  const std::vector<Window> w = plain.place(std::span(&q, 1), 400, 400);
  const WindowMeasurement m = plain.measure(img.view(), w)[0];
  EXPECT_TRUE(m.verdict != WindowVerdict::kValid || (m.centroid_px - truth).norm() > 0.3);
}

TEST(WindowManager, RefocusExcisesASpeckWhoseDimHaloTouchesTheBall) {
  // The tracker's levels: threshold 40, support 24 over a 14 DN background.
  // A speck off the ball's lower right whose dim halo (30 DN) reaches the
  // ball's rim: one blob with the ball at the support level, apart from it
  // at the threshold (the cross render's specks, 0.8 px of pull).
  std::mt19937 rng(5);
  const Eigen::Vector2d truth(200.4, 199.7);
  const double r = 16.0;
  const double d = (r + 5.0) / std::sqrt(2.0);
  TestImage img(400, 400);
  attention_testing::fill_noise(img, 14.0, 2.0, rng);
  attention_testing::paint_disc(img, truth.x() + d, truth.y() + d, 5.5, 30);
  attention_testing::paint_disc(img, truth.x() + d, truth.y() + d, 2.0, 200);
  attention_testing::render_ball(img, truth.x(), truth.y(), r);
  // A far glint makes the read refocus.
  attention_testing::paint_disc(img, truth.x() - 24.0, truth.y() - 24.0, 2.0, 200);
  WindowOptions o;
  o.threshold = 40;
  o.support_threshold = 24;
  const WindowRequest q = request(0, truth.x() + 1.0, truth.y() - 1.0, 4.0, r);
  auto measured = [&](const WindowOptions& options) {
    const WindowManager wm(options);
    const std::vector<Window> w = wm.place(std::span(&q, 1), 400, 400);
    EXPECT_EQ(w[0].step, 1);
    return wm.measure(img.view(), w)[0];
  };
  const WindowMeasurement m = measured(o);
  ASSERT_EQ(m.verdict, WindowVerdict::kValid) << to_string(m.verdict);
  EXPECT_TRUE(m.refocused);
  EXPECT_TRUE(m.isolated);
  EXPECT_LT((m.centroid_px - truth).norm(), 0.15);
  // Labelling at the support level only, the speck stays in the moments.
  WindowOptions support_only = o;
  support_only.bright_isolation = false;
  const WindowMeasurement p = measured(support_only);
  ASSERT_EQ(p.verdict, WindowVerdict::kValid) << to_string(p.verdict);
  EXPECT_GT((p.centroid_px - truth).norm(), 0.3);
}

TEST(WindowManager, PlaceAndMeasureIntoReuseStorage) {
  std::mt19937 rng(9);
  TestImage img(640, 480);
  attention_testing::fill_noise(img, 25.0, 7.0, rng);
  const std::vector<WindowRequest> q{request(0, 200, 200, 10.0), request(1, 230, 210, 2.0),
                                     request(2, 240, 190, 4.0)};
  const WindowManager wm;
  std::vector<Window> w;
  std::vector<WindowMeasurement> m;
  wm.place_into(q, 640, 480, w);
  wm.measure_into(img.view(), w, m);
  std::vector<const PixelRect*> storage;
  for (const Window& x : w) storage.push_back(x.excised.data());
  const Window* windows = w.data();
  const WindowMeasurement* measurements = m.data();
  wm.place_into(q, 640, 480, w);
  wm.measure_into(img.view(), w, m);
  EXPECT_EQ(w.data(), windows);
  EXPECT_EQ(m.data(), measurements);
  for (std::size_t i = 0; i < w.size(); ++i) EXPECT_EQ(w[i].excised.data(), storage[i]);
  // Three mutually overlapping windows: the last in priority loses two rects.
  int two = 0;
  for (const Window& x : w) two += x.excised.size() == 2;
  EXPECT_EQ(two, 1);
}

TEST(WindowManager, InvalidOptionsAreNamed) {
  WindowOptions o;
  o.pixel_budget = 4;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "window option pixel_budget = 4 is invalid: must be >= 16");
  try {
    WindowManager wm(o);
    FAIL() << "accepted an invalid budget";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex("^WindowManager: window option pixel_budget = 4")));
  }
  o = WindowOptions{};
  o.ballness.min_compactness = 2.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_EQ(error, "window option ballness: ballness limit min_compactness = 2 is invalid: must be in [0, 1]");
}

// The benchmark's scene, end to end: the full-frame search finds the balls,
// windows placed on its blobs measure them, and both agree with the truth.
TEST(AttentionScene, WindowsAndFullFrameSearchAgreeOnTheBenchmarkScene) {
  const attention_testing::StereoScene scene = attention_testing::make_stereo_scene(42);
  const WindowManager wm;
  for (int c = 0; c < 2; ++c) {
    BlobSearchOptions o;
    o.min_area_px = 300;  // the balls, not the lamp (240 px) or the specks
    o.max_area_px = 800;
    const std::vector<Blob> blobs = find_blobs(scene.image[c].view(), o);
    ASSERT_EQ(blobs.size(), 2u) << "camera " << c;
    std::vector<WindowRequest> q;
    for (int b = 0; b < 2; ++b) {
      const attention_testing::SceneBall& truth = scene.balls[c][b];
      WindowRequest r = request(b, truth.cx_px + 2.0, truth.cy_px - 1.5, 3.0, truth.radius_px);
      r.blur_px = std::hypot(truth.blur_dx_px, truth.blur_dy_px);
      r.blur_direction = Eigen::Vector2d(truth.blur_dx_px, truth.blur_dy_px).normalized();
      if (r.blur_px == 0) r.blur_direction.setZero();
      q.push_back(r);
    }
    const std::vector<WindowMeasurement> m = wm.measure(scene.image[c].view(), wm.place(q, 1280, 1024));
    for (int b = 0; b < 2; ++b) {
      const attention_testing::SceneBall& truth = scene.balls[c][b];
      ASSERT_EQ(m[b].verdict, WindowVerdict::kValid) << "camera " << c << " ball " << b;
      EXPECT_NEAR(m[b].centroid_px.x(), truth.cx_px, 0.15);
      EXPECT_NEAR(m[b].centroid_px.y(), truth.cy_px, 0.15);
      // The same pixels, both ways.
      const Blob& blob = std::abs(blobs[0].cx_px - truth.cx_px) < 5 ? blobs[0] : blobs[1];
      EXPECT_NEAR(blob.cx_px, m[b].centroid_px.x(), 1e-9);
      EXPECT_NEAR(blob.cy_px, m[b].centroid_px.y(), 1e-9);
      EXPECT_DOUBLE_EQ(blob.area_px, m[b].moments.m00_px);
    }
  }
}

}  // namespace
}  // namespace vigil
