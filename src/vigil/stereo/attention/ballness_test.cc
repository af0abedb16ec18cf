#include "vigil/stereo/attention/ballness.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "vigil/stereo/attention/test_scene.h"

namespace vigil {
namespace {

using attention_testing::TestImage;
constexpr std::uint8_t kThreshold = 128;

// A dark, noisy frame as the benchmark and the cameras see it.
TestImage background(int w, int h, std::mt19937& rng) {
  TestImage img(w, h);
  attention_testing::fill_noise(img, 25.0, 8.0, rng);
  return img;
}

BlobMoments moments_around(const TestImage& img, double cx, double cy, int half, int step) {
  const int x = static_cast<int>(std::lround(cx)), y = static_cast<int>(std::lround(cy));
  return window_moments(img.view(), PixelRect{x - half, y - half, x + half + 1, y + half + 1}, step, kThreshold);
}

TEST(Ballness, SingleShadedBallIsValidAtAnySizeAndStep) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const BallnessLimits limits;
  for (double r : {4.0, 6.0, 9.0, 12.0, 20.0}) {
    for (int step = 1; step <= 4; ++step) {
      // A ball must cover some 25 samples to be judged at all; coarser grids
      // on small balls are what the pixel budget is there to avoid.
      if (std::numbers::pi * r * r / (step * step) < 25) continue;
      for (int t = 0; t < 30; ++t) {
        TestImage img = background(120, 120, rng);
        const double cx = 60 + 4 * u(rng), cy = 60 + 4 * u(rng);
        attention_testing::render_ball(img, cx, cy, r);
        const BlobMoments m = moments_around(img, 62, 62, static_cast<int>(2 * r) + 6, step);
        SCOPED_TRACE(::testing::Message() << "r " << r << " step " << step << " ratio "
                                          << moment_shape(m).ratio() << " samples " << m.bright_samples);
        EXPECT_EQ(judge(m, limits, r), WindowVerdict::kValid);
        // The radius may be off by 15 % (a predicted depth).
        EXPECT_EQ(judge(m, limits, 1.15 * r), WindowVerdict::kValid);
        EXPECT_EQ(judge(m, limits, r / 1.15), WindowVerdict::kValid);
      }
    }
  }
}

TEST(Ballness, TwoMergedBallsAreNotABall) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const BallnessLimits limits;
  const double r = 10.0;
  // Centre distance from 0.8 r (heavily overlapping in the image: one ball
  // behind the other) to well apart; below ~0.7 r two balls are one disc
  // to any moment test, and the observer's two predictions say so instead.
  for (double d = 0.8 * r; d <= 5 * r; d += 0.2 * r) {
    for (int step = 1; step <= 3; ++step) {
      TestImage img = background(160, 160, rng);
      const double angle = std::numbers::pi * u(rng);
      const double cx = 80 + u(rng), cy = 80 + u(rng);
      attention_testing::render_ball(img, cx - 0.5 * d * std::cos(angle), cy - 0.5 * d * std::sin(angle), r);
      attention_testing::render_ball(img, cx + 0.5 * d * std::cos(angle), cy + 0.5 * d * std::sin(angle), r);
      const BlobMoments m = moments_around(img, 80, 80, 70, step);
      SCOPED_TRACE(::testing::Message() << "d/r " << d / r << " step " << step);
      EXPECT_EQ(judge(m, limits, r), WindowVerdict::kNotABall);
      // Without an expected size the shape alone must still tell.
      EXPECT_EQ(judge(m, limits, 0.0), WindowVerdict::kNotABall);
    }
  }
}

TEST(Ballness, FourBallsInASquareAreNotABall) {
  std::mt19937 rng(13);
  TestImage img = background(160, 160, rng);
  for (int i = 0; i < 4; ++i) attention_testing::render_ball(img, 60 + 40 * (i % 2), 60 + 40 * (i / 2), 10);
  const BlobMoments m = moments_around(img, 80, 80, 60, 1);
  EXPECT_LT(moment_shape(m).ratio(), 1.1);  // isotropic: the ratio test alone would pass it
  EXPECT_EQ(judge(m, BallnessLimits{}, 10.0), WindowVerdict::kNotABall);  // area
  EXPECT_EQ(judge(m, BallnessLimits{}, 0.0), WindowVerdict::kNotABall);   // compactness
}

TEST(Ballness, BallCutByTheImageOrWindowEdgeIsTruncated) {
  std::mt19937 rng(14);
  TestImage img = background(200, 120, rng);
  attention_testing::render_ball(img, 4.0, 60.0, 12);    // partly beyond the left edge
  attention_testing::render_ball(img, 100.0, 60.0, 12);
  const BallnessLimits limits;
  EXPECT_EQ(judge(window_moments(img.view(), PixelRect{-30, 30, 30, 90}, 1, kThreshold), limits, 12.0),
            WindowVerdict::kTruncated);
  // Cut by the window: the prediction was off by more than the window allows.
  EXPECT_EQ(judge(window_moments(img.view(), PixelRect{95, 30, 150, 90}, 1, kThreshold), limits, 12.0),
            WindowVerdict::kTruncated);
  EXPECT_EQ(judge(window_moments(img.view(), PixelRect{70, 30, 131, 91}, 1, kThreshold), limits, 12.0),
            WindowVerdict::kValid);
}

TEST(Ballness, BallPartlyHiddenByAnOccluderFails) {
  std::mt19937 rng(15);
  const double r = 12.0;
  for (double hidden = 0.25; hidden <= 0.8; hidden += 0.05) {
    for (int step = 1; step <= 2; ++step) {
      TestImage img = background(120, 120, rng);
      attention_testing::render_ball(img, 60.3, 59.6, r);
      // A dark object in front, its edge a chord hiding `hidden` of the disc's width.
      const int edge = static_cast<int>(std::lround(60.3 + r - 2 * r * hidden));
      attention_testing::paint_rect(img, PixelRect{edge, 0, 120, 120}, 30);
      const BlobMoments m = moments_around(img, 60, 60, 30, step);
      SCOPED_TRACE(::testing::Message() << "hidden " << hidden << " step " << step);
      const WindowVerdict v = judge(m, BallnessLimits{}, r);
      EXPECT_NE(v, WindowVerdict::kValid) << to_string(v);
      if (hidden >= 0.6) {
        EXPECT_EQ(v, WindowVerdict::kTruncated);
      }
    }
  }
}

TEST(Ballness, MotionBlurredBallPassesOnlyWhenTheBlurIsExpected) {
  std::mt19937 rng(16);
  const double r = 10.0;
  for (double blur : {12.0, 20.0, 30.0}) {
    for (double angle : {0.0, 0.5, 1.2, 2.5}) {
      TestImage img = background(160, 160, rng);
      const Eigen::Vector2d dir(std::cos(angle), std::sin(angle));
      attention_testing::render_ball(img, 80.2, 79.7, r, 250.0, blur * dir.x(), blur * dir.y());
      const BlobMoments m = moments_around(img, 80, 80, 45, 1);
      SCOPED_TRACE(::testing::Message() << "blur " << blur << " angle " << angle);
      ExpectedBall e{r, blur, dir};
      EXPECT_EQ(judge(m, BallnessLimits{}, e), WindowVerdict::kValid);
      // The blur's direction unknown: its length alone widens the band.
      e.blur_direction = Eigen::Vector2d::Zero();
      EXPECT_EQ(judge(m, BallnessLimits{}, e), WindowVerdict::kValid);
      // The thresholded smear is shorter than the blur (its ends are dim), so
      // a short one still passes for a round ball; longer ones must match.
      // Smeared across the expected direction: not this ball.
      e.blur_direction = Eigen::Vector2d(-dir.y(), dir.x());
      if (blur >= 20) {
        EXPECT_EQ(judge(m, BallnessLimits{}, e), WindowVerdict::kNotABall);
      }
      // Not expecting a blur: too elongated for a still ball.
      if (blur >= 30) {
        EXPECT_EQ(judge(m, BallnessLimits{}, r), WindowVerdict::kNotABall);
      }
      // The centroid is the mid-exposure position.
      EXPECT_NEAR(m.cx_px, 80.2, 0.3);
      EXPECT_NEAR(m.cy_px, 79.7, 0.3);
    }
  }
}

// A fresh track's velocity is a guess: a ball smeared along its real motion
// fails the orientation check against the guessed direction, and the guess
// is too uncertain to name one, so the check is skipped; a well-known
// velocity keeps it.
TEST(Ballness, BlurDirectionOnlyWhenTheVelocityIsKnown) {
  std::mt19937 rng(17);
  const double r = 10.0, blur = 20.0;
  const Eigen::Vector2d real(-0.6, -0.8);
  TestImage img = background(160, 160, rng);
  attention_testing::render_ball(img, 80.2, 79.7, r, 250.0, blur * real.x(), blur * real.y());
  const BlobMoments m = moments_around(img, 80, 80, 45, 1);
  const double tolerance = BallnessLimits{}.max_orientation_error_rad;
  // The guess: nearly still, 4 m/s 1-sigma (some 2000 px/s in the image).
  const Eigen::Vector2d guessed(1.0, 40.0);
  const Eigen::Matrix2d guess_cov = Eigen::Matrix2d::Identity() * 2000.0 * 2000.0;
  ExpectedBall e{r, 0.1, guessed.normalized()};
  EXPECT_EQ(judge(m, BallnessLimits{}, e), WindowVerdict::kNotABall);
  e.blur_direction = known_blur_direction(guessed, guess_cov, tolerance);
  EXPECT_TRUE(e.blur_direction.isZero());
  EXPECT_EQ(judge(m, BallnessLimits{}, e), WindowVerdict::kValid);
  // Known to 1 % across the motion: the direction stands.
  const Eigen::Vector2d flying(300.0, -1200.0);
  const Eigen::Matrix2d known_cov = Eigen::Matrix2d::Identity() * 12.0 * 12.0;
  EXPECT_LT((known_blur_direction(flying, known_cov, tolerance) - flying.normalized()).norm(), 1e-12);
  // The boundary: 2 sigma across = speed tan(tolerance).
  const double speed = flying.norm();
  const double s_edge = 0.5 * speed * std::tan(tolerance);
  EXPECT_FALSE(known_blur_direction(flying, Eigen::Matrix2d::Identity() * std::pow(0.99 * s_edge, 2), tolerance).isZero());
  EXPECT_TRUE(known_blur_direction(flying, Eigen::Matrix2d::Identity() * std::pow(1.01 * s_edge, 2), tolerance).isZero());
  EXPECT_TRUE(known_blur_direction(Eigen::Vector2d::Zero(), known_cov, tolerance).isZero());
}

TEST(Ballness, NoiseAloneIsEmpty) {
  std::mt19937 rng(17);
  TestImage img = background(100, 100, rng);
  img.at(50, 50) = 255;  // a glint
  img.at(51, 50) = 255;
  const BlobMoments m = window_moments(img.view(), PixelRect{20, 20, 80, 80}, 1, kThreshold);
  EXPECT_EQ(m.bright_samples, 2);
  EXPECT_EQ(judge(m, BallnessLimits{}, 10.0), WindowVerdict::kEmpty);
  EXPECT_EQ(judge(BlobMoments{}, BallnessLimits{}, 10.0), WindowVerdict::kEmpty);
  // A larger glint: above the absolute minimum, but far too small to be
  // what is left of the expected ball.
  attention_testing::paint_rect(img, PixelRect{30, 30, 34, 34}, 255);
  const BlobMoments glint = window_moments(img.view(), PixelRect{20, 20, 45, 45}, 1, kThreshold);
  EXPECT_EQ(glint.m00_px, 16.0);
  EXPECT_EQ(judge(glint, BallnessLimits{}, 12.0), WindowVerdict::kEmpty);
  EXPECT_EQ(judge(glint, BallnessLimits{}, 2.5), WindowVerdict::kValid);  // a far ball of that size
}

TEST(Ballness, BallCutByTheImageBorderIsPlacedFromItsVisiblePart) {
  // A ball entering through the top border: its centre above, at or below
  // the first row. The visible segment's centroid is biased into the image
  // by several pixels; edge_cut_ball recovers the centre from the far edge
  // and the known radius.
  const double r = 12.0;
  const BallnessLimits limits;
  // A hard threshold on a flat-lit ball: half a pixel of rim inset.
  EdgeCutLimits cut;
  cut.rim_inset_px = 0.5;
  const PixelRect frame{0, 0, 120, 100};
  const ExpectedBall expected{r, 0.0, Eigen::Vector2d::Zero()};
  for (double cy : {-4.0, 0.3, 5.7}) {
    TestImage img(120, 100, 20);
    attention_testing::paint_disc(img, 60.2, cy, r, 230);
    const PixelRect window{30, 0, 91, static_cast<int>(cy + 2 * r)};
    const BlobMoments m = window_moments(img.view(), window, 1, kThreshold);
    ASSERT_EQ(judge(m, limits, expected), WindowVerdict::kTruncated) << cy;
    EXPECT_GT(m.cy_px - cy, 1.5) << cy;  // the plain centroid is well off
    const auto ball = edge_cut_ball(m, expected, window, frame, limits, cut);
    ASSERT_TRUE(ball.has_value()) << cy;
    EXPECT_NEAR(ball->centre_px.x(), 60.2, 0.3) << cy;
    EXPECT_NEAR(ball->centre_px.y(), cy, 0.8) << cy;
    // Across the border the inference is less certain than along it.
    EXPECT_GT(ball->covariance_px2(1, 1), ball->covariance_px2(0, 0));
    EXPECT_GT(std::sqrt(ball->covariance_px2(1, 1)), std::abs(ball->centre_px.y() - cy) / 3.0);
  }
  // Not a ball's segment: a bar along the border (too wide), a sliver, and
  // a blob that reaches the window's inner side as well.
  TestImage bar(120, 100, 20);
  attention_testing::paint_rect(bar, PixelRect{20, 0, 100, 8}, 230);
  const PixelRect wide{10, 0, 111, 30};
  EXPECT_FALSE(edge_cut_ball(window_moments(bar.view(), wide, 1, kThreshold), expected, wide, frame, limits, cut));
  TestImage sliver(120, 100, 20);
  attention_testing::paint_disc(sliver, 60.0, -10.5, r, 230);
  EXPECT_FALSE(edge_cut_ball(window_moments(sliver.view(), wide, 1, kThreshold), expected, wide, frame, limits, cut));
  TestImage inner(120, 100, 20);
  attention_testing::paint_disc(inner, 60.0, 3.0, r, 230);
  const PixelRect tight{30, 0, 91, 10};
  EXPECT_FALSE(edge_cut_ball(window_moments(inner.view(), tight, 1, kThreshold), expected, tight, frame, limits, cut));
  // A corner cut has two unknowns.
  TestImage corner(120, 100, 20);
  attention_testing::paint_disc(corner, 2.0, 2.0, r, 230);
  const PixelRect at_corner{0, 0, 40, 40};
  EXPECT_FALSE(edge_cut_ball(window_moments(corner.view(), at_corner, 1, kThreshold), expected, at_corner, frame,
                             limits, cut));
}

TEST(Ballness, VerdictNamesRoundTrip) {
  for (WindowVerdict v : {WindowVerdict::kValid, WindowVerdict::kEmpty, WindowVerdict::kNotABall,
                          WindowVerdict::kTruncated}) {
    EXPECT_EQ(window_verdict_from_string(to_string(v)), v);
  }
  EXPECT_STREQ(to_string(WindowVerdict::kNotABall), "not_a_ball");
  EXPECT_FALSE(window_verdict_from_string("Valid").has_value());
}

TEST(Ballness, CentroidSigmaGrowsWithTheStepAndFallsWithTheSize) {
  BlobMoments m;
  m.m00_px = std::numbers::pi * 100;  // radius 10
  m.step = 1;
  const CentroidNoise noise;
  // sigma^2 = sigma0^2 + g^2 s^3 / (12 pi r), by hand at step 4.
  m.step = 4;
  EXPECT_NEAR(centroid_sigma_px(m, noise),
              std::sqrt(0.05 * 0.05 + 1.25 * 1.25 * 64 / (12 * std::numbers::pi * 10)), 1e-12);
  double previous = 0;
  for (int step = 1; step <= 8; ++step) {
    m.step = step;
    EXPECT_GT(centroid_sigma_px(m, noise), previous);
    previous = centroid_sigma_px(m, noise);
  }
  BlobMoments big = m;
  big.m00_px *= 4;
  EXPECT_NEAR(centroid_sigma_px(big, CentroidNoise{0.0, 1.25}), centroid_sigma_px(m, CentroidNoise{0.0, 1.25}) / std::sqrt(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(centroid_sigma_px(m, CentroidNoise{0.05, 0.0}), 0.05);
  EXPECT_TRUE(std::isfinite(centroid_sigma_px(BlobMoments{})));
}

TEST(Ballness, MomentShapeOfAKnownMatrix) {
  BlobMoments m;
  // R(30 deg) diag(9, 4) R^T.
  const double c = std::cos(std::numbers::pi / 6), s = std::sin(std::numbers::pi / 6);
  m.mu20_px2 = 9 * c * c + 4 * s * s;
  m.mu02_px2 = 9 * s * s + 4 * c * c;
  m.mu11_px2 = (9 - 4) * c * s;
  const MomentShape shape = moment_shape(m);
  EXPECT_NEAR(shape.lambda_major_px2, 9.0, 1e-12);
  EXPECT_NEAR(shape.lambda_minor_px2, 4.0, 1e-12);
  EXPECT_NEAR(shape.major_axis_rad, std::numbers::pi / 6, 1e-12);
  EXPECT_NEAR(shape.ratio(), 2.25, 1e-12);
  // A filled ellipse with these moments has semi-axes 2 sqrt(lambda): area
  // pi * 6 * 4, compactness 1.
  EXPECT_NEAR(shape.compactness(std::numbers::pi * 24), 1.0, 1e-12);
}

TEST(Ballness, InvalidLimitsAreNamed) {
  BallnessLimits limits;
  std::string error;
  EXPECT_TRUE(limits.IsValid(&error));
  limits.max_area_ratio = 0.9;
  EXPECT_FALSE(limits.IsValid(&error));
  EXPECT_EQ(error, "ballness limit max_area_ratio = 0.9 is invalid: must be > 1");
}

}  // namespace
}  // namespace vigil
