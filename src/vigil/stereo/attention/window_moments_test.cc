#include "vigil/stereo/attention/window_moments.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "vigil/stereo/attention/ballness.h"
#include "vigil/stereo/attention/subpixel_centroid.h"
#include "vigil/stereo/attention/test_scene.h"

namespace vigil {
namespace {

using attention_testing::TestImage;

// Every grid point (x0g + i step, y0g + j step) of the window, clipped to
// the image, that is not excised, in order: the sampling by definition.
// Shares no code with window_moments; the grid origin is the one its header
// documents (centred in the clipped window).
template <typename Visit>
void for_each_sample(const TestImage& img, PixelRect w, int step, const std::vector<PixelRect>& excised,
                     Visit&& visit) {
  w = w.intersect(PixelRect{0, 0, img.width, img.height});
  if (w.empty()) return;
  const int nx = (w.width() + step - 1) / step, ny = (w.height() + step - 1) / step;
  const int gx = w.x0 + ((w.width() - 1) - (nx - 1) * step) / 2;
  const int gy = w.y0 + ((w.height() - 1) - (ny - 1) * step) / 2;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const int x = gx + i * step, y = gy + j * step;
      bool cut = false;
      for (const PixelRect& e : excised) cut = cut || e.contains(x, y);
      if (!cut) visit(x, y, img.at(x, y));
    }
  }
}

// The moments by definition, in doubles, pixel by pixel.
BlobMoments brute_force(const TestImage& img, PixelRect w, int step, std::uint8_t threshold,
                        const std::vector<PixelRect>& excised = {}) {
  BlobMoments m;
  m.step = step;
  double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for_each_sample(img, w, step, excised, [&](int x, int y, int value) {
    ++m.pixels_examined;
    if (value < threshold) return;
    n += 1;
    sx += x;
    sy += y;
    sxx += double(x) * x;
    syy += double(y) * y;
    sxy += double(x) * y;
  });
  m.bright_samples = static_cast<long>(n);
  if (n == 0) return m;
  m.m00_px = n * step * step;
  m.cx_px = sx / n;
  m.cy_px = sy / n;
  m.mu20_px2 = sxx / n - m.cx_px * m.cx_px;
  m.mu02_px2 = syy / n - m.cy_px * m.cy_px;
  m.mu11_px2 = sxy / n - m.cx_px * m.cy_px;
  return m;
}

void expect_same_moments(const BlobMoments& got, const BlobMoments& want, const char* what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(got.bright_samples, want.bright_samples);
  EXPECT_EQ(got.pixels_examined, want.pixels_examined);
  EXPECT_EQ(got.step, want.step);
  EXPECT_DOUBLE_EQ(got.m00_px, want.m00_px);
  EXPECT_NEAR(got.cx_px, want.cx_px, 1e-9);
  EXPECT_NEAR(got.cy_px, want.cy_px, 1e-9);
  EXPECT_NEAR(got.mu20_px2, want.mu20_px2, 1e-7);
  EXPECT_NEAR(got.mu02_px2, want.mu02_px2, 1e-7);
  EXPECT_NEAR(got.mu11_px2, want.mu11_px2, 1e-7);
}

// Random ellipses on a noisy background, random windows (odd sizes and
// offsets, so the 16-pixel SIMD blocks start and end everywhere, some
// clipped by the image), every step from 1 to 7, padded rows.
TEST(WindowMoments, MatchesBruteForceOnRandomScenes) {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int scene = 0; scene < 20; ++scene) {
    TestImage img(181 + scene, 143, 0, /*padding=*/scene % 3 * 7);
    attention_testing::fill_noise(img, 40.0, 30.0, rng);  // some noise crosses the threshold
    for (int k = 0; k < 4; ++k) {
      attention_testing::paint_ellipse(img, u(rng) * img.width, u(rng) * img.height, 3 + 15 * u(rng),
                                       3 + 10 * u(rng), 3.0 * u(rng), 200);
    }
    for (int trial = 0; trial < 10; ++trial) {
      const int x0 = static_cast<int>(u(rng) * img.width) - 20, y0 = static_cast<int>(u(rng) * img.height) - 20;
      const PixelRect w{x0, y0, x0 + 1 + static_cast<int>(u(rng) * 90), y0 + 1 + static_cast<int>(u(rng) * 70)};
      const int step = 1 + trial % 7;
      expect_same_moments(window_moments(img.view(), w, step, 128), brute_force(img, w, step, 128), "window");
    }
  }
}

TEST(WindowMoments, DiscMatchesAnalyticMoments) {
  TestImage img(100, 100);
  const double cx = 47.3, cy = 52.8, r = 12.0;
  attention_testing::paint_disc(img, cx, cy, r, 255);
  const BlobMoments m = window_moments(img.view(), PixelRect{20, 20, 80, 80}, 1, 128);
  // Pixel centres inside a disc of radius 12: the area is pi r^2 to a few
  // tenths of a percent, the rest to the rim's quantisation.
  EXPECT_NEAR(m.m00_px, std::numbers::pi * r * r, 0.02 * std::numbers::pi * r * r);
  EXPECT_NEAR(m.cx_px, cx, 0.1);
  EXPECT_NEAR(m.cy_px, cy, 0.1);
  EXPECT_NEAR(m.mu20_px2, r * r / 4, 0.03 * r * r / 4);
  EXPECT_NEAR(m.mu02_px2, r * r / 4, 0.03 * r * r / 4);
  EXPECT_NEAR(m.mu11_px2, 0.0, 0.01 * r * r / 4);
  EXPECT_FALSE(m.touches_window_edge);
  EXPECT_EQ(m.pixels_examined, 60 * 60);
  EXPECT_EQ(m.bright_bbox.x0, 36);  // ceil(47.3 - 12)
  EXPECT_EQ(m.bright_bbox.x1, 60);  // floor(47.3 + 12) + 1
}

TEST(WindowMoments, EllipseMatchesAnalyticMoments) {
  TestImage img(120, 120);
  const double a = 16.0, b = 7.0, theta = 0.6;
  attention_testing::paint_ellipse(img, 60.4, 59.7, a, b, theta, 255);
  const BlobMoments m = window_moments(img.view(), PixelRect{30, 30, 90, 90}, 1, 128);
  // A filled ellipse has covariance R diag(a^2/4, b^2/4) R^T.
  const double c = std::cos(theta), s = std::sin(theta);
  const double l1 = a * a / 4, l2 = b * b / 4;
  EXPECT_NEAR(m.m00_px, std::numbers::pi * a * b, 0.02 * std::numbers::pi * a * b);
  EXPECT_NEAR(m.mu20_px2, c * c * l1 + s * s * l2, 0.03 * l1);
  EXPECT_NEAR(m.mu02_px2, s * s * l1 + c * c * l2, 0.03 * l1);
  EXPECT_NEAR(m.mu11_px2, c * s * (l1 - l2), 0.03 * l1);
  const MomentShape shape = moment_shape(m);
  EXPECT_NEAR(shape.major_axis_rad, theta, 0.01);
  EXPECT_NEAR(shape.ratio(), l1 / l2, 0.05 * l1 / l2);
}

// Subsampling keeps the centroid within a fraction of a pixel, and within
// the noise model that the window manager reports (CentroidNoise), over
// random positions of the ball relative to the sampling grid.
TEST(WindowMoments, SubsampledCentroidStaysWithinTheNoiseModel) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (double r : {4.0, 6.0, 9.0, 12.0, 18.0}) {
    for (int step = 1; step <= 8; ++step) {
      if (std::numbers::pi * r * r / (step * step) < 10) continue;  // too few samples to judge a ball
      double sum_sq = 0, worst = 0, sigma = 0;
      const int trials = 300;
      for (int t = 0; t < trials; ++t) {
        TestImage img(120, 120, 25);  // dark: noise would not reach the threshold anyway
        const double cx = 55 + step * u(rng), cy = 55 + step * u(rng);  // every grid phase
        attention_testing::render_ball(img, cx, cy, r);
        const BlobMoments m = window_moments(img.view(), PixelRect{15, 15, 106, 106}, step, 128);
        ASSERT_GT(m.bright_samples, 0);
        const double e = std::hypot(m.cx_px - cx, m.cy_px - cy) / std::sqrt(2.0);  // per axis
        sum_sq += e * e;
        worst = std::max(worst, e);
        sigma += centroid_sigma_px(m) / trials;
      }
      const double rms = std::sqrt(sum_sq / trials);
      SCOPED_TRACE(::testing::Message() << "r " << r << " step " << step << " rms " << rms << " worst " << worst
                                        << " model " << sigma);
      EXPECT_LT(rms, sigma);
      EXPECT_GT(rms, 0.4 * sigma);  // and the model is not uselessly loose
      EXPECT_LT(worst, 3.5 * sigma);
      if (step == 1) {
        EXPECT_LT(worst, 0.15);
      }
    }
  }
}

TEST(WindowMoments, ExcisedPixelsAreNeitherReadNorCounted) {
  TestImage img(100, 80);
  attention_testing::paint_disc(img, 30, 40, 8, 255);
  attention_testing::paint_disc(img, 70, 40, 8, 255);
  const PixelRect window{10, 20, 95, 60};
  const std::vector<PixelRect> excised{{58, 25, 85, 55}};  // the right disc with a margin
  const BlobMoments m = window_moments(img.view(), window, 1, 128, excised);

  TestImage left_only(100, 80);
  attention_testing::paint_disc(left_only, 30, 40, 8, 255);
  const BlobMoments want = window_moments(left_only.view(), window, 1, 128);
  EXPECT_EQ(m.bright_samples, want.bright_samples);
  EXPECT_DOUBLE_EQ(m.cx_px, want.cx_px);
  EXPECT_DOUBLE_EQ(m.mu20_px2, want.mu20_px2);
  EXPECT_EQ(m.pixels_examined, window.area() - excised[0].area());
  EXPECT_FALSE(m.touches_excised);
  expect_same_moments(m, brute_force(img, window, 1, 128, excised), "excised");

  // Several overlapping excisions, also beyond the window, and a step.
  const std::vector<PixelRect> many{{58, 25, 85, 55}, {80, 0, 200, 45}, {0, 0, 15, 100}};
  for (int step = 1; step <= 4; ++step) {
    expect_same_moments(window_moments(img.view(), window, step, 128, many), brute_force(img, window, step, 128, many),
                        "many");
  }
}

TEST(WindowMoments, BlobCutByAnExcisionIsFlagged) {
  TestImage img(100, 80);
  attention_testing::paint_disc(img, 50, 40, 10, 255);
  for (int step = 1; step <= 3; ++step) {
    // The excised rectangle covers the disc's right part.
    const std::vector<PixelRect> right{{55, 0, 100, 80}};
    EXPECT_TRUE(window_moments(img.view(), PixelRect{20, 10, 80, 70}, step, 128, right).touches_excised);
    // Cut from below: only the row under the rectangle is near it.
    const std::vector<PixelRect> below{{0, 45, 100, 80}};
    EXPECT_TRUE(window_moments(img.view(), PixelRect{20, 10, 80, 70}, step, 128, below).touches_excised);
    // A gap of a few pixels: no contact.
    const std::vector<PixelRect> apart{{64, 0, 100, 80}};
    EXPECT_FALSE(window_moments(img.view(), PixelRect{20, 10, 80, 70}, step, 128, apart).touches_excised);
  }
}

TEST(WindowMoments, BlobOnTheWindowOrImageEdgeIsFlagged) {
  TestImage img(100, 80);
  attention_testing::paint_disc(img, 50, 40, 10, 255);
  attention_testing::paint_disc(img, 2, 40, 10, 255);  // cut by the image's left edge
  EXPECT_FALSE(window_moments(img.view(), PixelRect{30, 20, 71, 61}, 1, 128).touches_window_edge);
  EXPECT_TRUE(window_moments(img.view(), PixelRect{45, 20, 71, 61}, 1, 128).touches_window_edge);
  EXPECT_TRUE(window_moments(img.view(), PixelRect{30, 35, 71, 61}, 2, 128).touches_window_edge);
  // A window reaching beyond the image is clipped; the ball on the edge is cut.
  const BlobMoments m = window_moments(img.view(), PixelRect{-20, 20, 20, 61}, 1, 128);
  EXPECT_TRUE(m.touches_window_edge);
  EXPECT_EQ(m.pixels_examined, 20 * 41);
}

TEST(WindowMoments, WindowOutsideTheImageReadsNothing) {
  TestImage img(50, 50, 255);
  for (const PixelRect& w : {PixelRect{-30, 0, -1, 50}, PixelRect{50, 0, 80, 50}, PixelRect{0, 60, 50, 90},
                             PixelRect{10, 10, 10, 30}}) {
    const BlobMoments m = window_moments(img.view(), w, 1, 128);
    EXPECT_EQ(m.pixels_examined, 0);
    EXPECT_EQ(m.bright_samples, 0);
    EXPECT_EQ(m.m00_px, 0.0);
  }
  EXPECT_EQ(window_moments(ImageView{}, PixelRect{0, 0, 10, 10}, 1, 128).pixels_examined, 0);
}

TEST(WindowMoments, ThresholdIsInclusive) {
  TestImage img(40, 20, 127);
  img.at(5, 5) = 128;
  img.at(30, 7) = 200;
  const BlobMoments m = window_moments(img.view(), PixelRect{0, 0, 40, 20}, 1, 128);
  EXPECT_EQ(m.bright_samples, 2);
  EXPECT_DOUBLE_EQ(m.cx_px, 17.5);
  EXPECT_DOUBLE_EQ(m.cy_px, 6.0);
}

// The support moments (second threshold) and the background mean, by
// definition, on the same grid as brute_force.
struct SupportTruth {
  long samples = 0;
  double cx = 0, cy = 0, background = 0;
  long background_samples = 0;
};
SupportTruth brute_force_support(const TestImage& img, PixelRect w, int step, std::uint8_t support,
                                 const std::vector<PixelRect>& excised) {
  SupportTruth t;
  double sx = 0, sy = 0, sb = 0;
  for_each_sample(img, w, step, excised, [&](int x, int y, int value) {
    if (value < support) {
      sb += value;
      ++t.background_samples;
      return;
    }
    ++t.samples;
    sx += x;
    sy += y;
  });
  if (t.samples > 0) t.cx = sx / t.samples, t.cy = sy / t.samples;
  if (t.background_samples > 0) t.background = sb / t.background_samples;
  return t;
}

// The two-level pass gives the same moments at the threshold as the
// one-level pass, and the support moments and background by definition,
// for every step, odd window sizes and excisions (the SIMD blocks start and
// end everywhere).
TEST(WindowMoments, SupportMomentsMatchBruteForce) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int scene = 0; scene < 12; ++scene) {
    TestImage img(173 + scene, 131, 0, /*padding=*/scene % 2 * 5);
    attention_testing::fill_noise(img, 30.0, 20.0, rng);
    for (int b = 0; b < 3; ++b)
      attention_testing::render_ball(img, 20 + 130 * u(rng), 20 + 90 * u(rng), 4 + 10 * u(rng), 200.0);
    for (int trial = 0; trial < 10; ++trial) {
      const int x0 = static_cast<int>(u(rng) * 100) - 10, y0 = static_cast<int>(u(rng) * 80) - 10;
      const PixelRect w{x0, y0, x0 + 17 + static_cast<int>(u(rng) * 90), y0 + 13 + static_cast<int>(u(rng) * 70)};
      std::vector<PixelRect> excised;
      if (trial % 3 == 0) excised.push_back(PixelRect{x0 + 5, y0 + 4, x0 + 21, y0 + 15});
      const int step = 1 + trial % 5;
      const std::uint8_t support = static_cast<std::uint8_t>(40 + trial * 3), threshold = 110;
      const BlobMoments one = window_moments(img.view(), w, step, threshold, excised);
      const BlobMoments two = window_moments(img.view(), w, step, threshold, excised, support);
      SCOPED_TRACE(::testing::Message() << "scene " << scene << " trial " << trial);
      expect_same_moments(two, one, "two-level vs one-level");
      EXPECT_EQ(two.touches_window_edge, one.touches_window_edge);
      EXPECT_EQ(two.touches_excised, one.touches_excised);
      const SupportTruth t = brute_force_support(img, w, step, support, excised);
      EXPECT_EQ(two.support_threshold, support);
      EXPECT_EQ(two.support_samples, t.samples);
      EXPECT_DOUBLE_EQ(two.support_m00_px, static_cast<double>(t.samples) * step * step);
      EXPECT_EQ(two.background_samples, t.background_samples);
      if (t.samples > 0) {
        EXPECT_NEAR(two.support_cx_px, t.cx, 1e-9);
        EXPECT_NEAR(two.support_cy_px, t.cy, 1e-9);
      }
      if (t.background_samples > 0) {
        EXPECT_NEAR(two.background_dn, t.background, 1e-9);
      }
      EXPECT_EQ(one.support_samples, 0);  // none asked for
    }
  }
}

// A ball as the rig's cameras see it: Lambertian plus ambient under a lamp
// above (towards -y in the image), on a 14 DN background, anti-aliased by
// 4 x 4 supersampling and smeared by (blur_dx, blur_dy) during the exposure.
// (cx, cy) is the centre at mid-exposure. Sensor noise is added afterwards.
void render_lit_ball(TestImage& img, double cx, double cy, double r, double blur_dx, double blur_dy) {
  const double background = 14.0, lit = 235.0 - background, ambient = 0.35;
  const Eigen::Vector3d lamp = Eigen::Vector3d(0.2, -0.75, 0.6).normalized();  // x right, y down, z to the camera
  const int n_time = 12;
  const double reach = r + 0.5 * std::hypot(blur_dx, blur_dy) + 1.0;
  for (int y = static_cast<int>(cy - reach); y <= static_cast<int>(cy + reach) + 1; ++y) {
    for (int x = static_cast<int>(cx - reach); x <= static_cast<int>(cx + reach) + 1; ++x) {
      double sum = 0.0;
      for (int t = 0; t < n_time; ++t) {
        const double f = (t + 0.5) / n_time - 0.5;
        for (int sy = 0; sy < 4; ++sy) {
          for (int sx = 0; sx < 4; ++sx) {
            const double px = (x - 0.5 + (sx + 0.5) / 4.0 - cx - f * blur_dx) / r;
            const double py = (y - 0.5 + (sy + 0.5) / 4.0 - cy - f * blur_dy) / r;
            const double d2 = px * px + py * py;
            if (d2 > 1.0) continue;
            const Eigen::Vector3d n(px, py, std::sqrt(1.0 - d2));
            sum += lit * (ambient + (1.0 - ambient) * std::max(0.0, n.dot(lamp)));
          }
        }
      }
      img.at(x, y) = attention_testing::clamp_u8(background + sum / (16.0 * n_time));
    }
  }
}

// The binary centroid of a lamp-lit ball leans towards the lamp (its lit rim
// passes the threshold at a lower coverage than its shadowed rim, and the
// blur stretches that); the centroid extrapolated to the background does
// not. Random sub-pixel positions, radii, blurs and noise.
TEST(SubpixelCentroid, LampLitBlurredBallIsNotPulledTowardsTheLamp) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int trials = 200;
  Eigen::Vector2d bias_binary = Eigen::Vector2d::Zero(), bias_sub = Eigen::Vector2d::Zero();
  double sq_sub = 0.0;
  int extrapolated = 0;
  for (int t = 0; t < trials; ++t) {
    TestImage img(96, 96, 0);
    attention_testing::fill_noise(img, 14.0, 2.0, rng);
    const double cx = 46 + u(rng), cy = 46 + u(rng), r = 10 + 8 * u(rng);
    const double blur = 6.0 * u(rng), angle = 2.0 * std::numbers::pi * u(rng);
    TestImage ball = img;
    render_lit_ball(ball, cx, cy, r, blur * std::cos(angle), blur * std::sin(angle));
    // Noise on the ball too: re-add it where the ball was drawn.
    std::normal_distribution<double> noise(0.0, 2.0);
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 96; ++x)
        if (ball.at(x, y) != img.at(x, y)) ball.at(x, y) = attention_testing::clamp_u8(ball.at(x, y) + noise(rng));
    const BlobMoments m = window_moments(ball.view(), PixelRect{8, 8, 88, 88}, 1, 40, {}, 24);
    ASSERT_GT(m.bright_samples, 0);
    const SubpixelCentroid c = subpixel_centroid(m, 40);
    extrapolated += c.extrapolated;
    bias_binary += (Eigen::Vector2d(m.cx_px, m.cy_px) - Eigen::Vector2d(cx, cy)) / trials;
    bias_sub += (c.centre_px - Eigen::Vector2d(cx, cy)) / trials;
    sq_sub += (c.centre_px - Eigen::Vector2d(cx, cy)).squaredNorm() / (2.0 * trials);
    // Extrapolated: the binary centroid's noise (a fallback adds its lean).
    if (c.extrapolated) {
      EXPECT_NEAR(c.sigma_px, centroid_sigma_px(m), 1e-12);
    }
  }
  SCOPED_TRACE(::testing::Message() << "binary bias (" << bias_binary.x() << ", " << bias_binary.y()
                                    << ") px, extrapolated (" << bias_sub.x() << ", " << bias_sub.y()
                                    << ") px, rms " << std::sqrt(sq_sub));
  // A rare noise pixel on the window's outer ring makes a trial fall back.
  EXPECT_GE(extrapolated, trials * 95 / 100);
  // The binary centroid fails the bound below by three times (the renders
  // show the same: -0.32 px against -0.06 px towards the lamp).
  EXPECT_LT(bias_binary.y(), -0.2);
  EXPECT_LT(bias_sub.norm(), 0.08);
  EXPECT_LT(std::sqrt(sq_sub), 0.15);
}

// Without support moments, or with a support blob that may be cut, the
// centroid is the binary one.
TEST(SubpixelCentroid, FallsBackToTheBinaryCentroid) {
  TestImage img(80, 80, 14);
  render_lit_ball(img, 40.3, 39.6, 12.0, 3.0, 1.0);
  const PixelRect window{10, 10, 70, 70};
  const BlobMoments binary = window_moments(img.view(), window, 1, 40);
  const SubpixelCentroid a = subpixel_centroid(binary, 40);
  EXPECT_FALSE(a.extrapolated);
  EXPECT_DOUBLE_EQ(a.centre_px.x(), binary.cx_px);
  EXPECT_DOUBLE_EQ(a.centre_px.y(), binary.cy_px);
  // A support threshold at or above the threshold is no support.
  EXPECT_FALSE(subpixel_centroid(window_moments(img.view(), window, 1, 40, {}, 40), 40).extrapolated);
  // The support reaches an excised rectangle (its rim continues there).
  const std::vector<PixelRect> excised{PixelRect{10, 10, 70, 27}};
  const BlobMoments cut = window_moments(img.view(), window, 1, 40, excised, 24);
  EXPECT_TRUE(cut.support_touches);
  const SubpixelCentroid fallback = subpixel_centroid(cut, 40);
  EXPECT_FALSE(fallback.extrapolated);
  // Asked for, not possible: the binary centroid's lean (0.012 px per grey
  // level over the background) joins its noise; not asked for, it does not.
  EXPECT_NEAR(fallback.sigma_px, std::hypot(centroid_sigma_px(cut), 0.012 * (39.5 - cut.background_dn)), 1e-9);
  EXPECT_NEAR(a.sigma_px, centroid_sigma_px(binary), 1e-12);
  // Whole: extrapolated, and away from the binary centroid (below it: the
  // lamp is above).
  const BlobMoments whole = window_moments(img.view(), window, 1, 40, {}, 24);
  const SubpixelCentroid c = subpixel_centroid(whole, 40);
  EXPECT_TRUE(c.extrapolated);
  EXPECT_GT(c.centre_px.y(), binary.cy_px + 0.05);
}

}  // namespace
}  // namespace vigil
