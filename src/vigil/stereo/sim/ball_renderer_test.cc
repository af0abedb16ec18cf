// The renderer decides what the sensor can possibly measure: if its balls are
// off by a fraction of a pixel, or its blur points the wrong way, or its noise
// is not what was asked, every accuracy figure downstream is wrong. Expected
// values come from the camera model, not from the renderer's own projection.
#include "vigil/stereo/sim/ball_renderer.h"

#include "vigil/stereo/sim/juggle_rig.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vigil::sim {
namespace {

constexpr double kRadius = 0.035;

// A ball that stays at p, or moves at constant velocity v from p at t = 0.
TrajectorySegment still(const Eigen::Vector3d& p) {
  TrajectorySegment s;
  s.kind = SegmentKind::kHand;
  s.t0_s = -10.0;
  s.t1_s = 10.0;
  s.knots = {Knot{-10.0, p, Eigen::Vector3d::Zero()}, Knot{10.0, p, Eigen::Vector3d::Zero()}};
  return s;
}
TrajectorySegment moving(const Eigen::Vector3d& p, const Eigen::Vector3d& v) {
  TrajectorySegment s;
  s.kind = SegmentKind::kFlight;
  s.t0_s = -10.0;
  s.t1_s = 10.0;
  s.analytic = true;
  s.knots = {Knot{-10.0, p - 10.0 * v, v}};
  return s;
}
TrajectorySegment lost() {
  TrajectorySegment s;
  s.kind = SegmentKind::kLost;
  s.t0_s = -10.0;
  s.t1_s = 10.0;
  return s;
}
JuggleScenario scene_of(std::vector<TrajectorySegment> balls) {
  std::vector<std::vector<TrajectorySegment>> segs;
  for (auto& b : balls) segs.push_back({b});
  return JuggleScenario("test", 1.0, kRadius, std::move(segs), {}, {});
}

RenderOptions clean() {
  RenderOptions o;
  o.noise_sigma_dn = 0.0;
  o.static_spots = 0;
  o.moving_spot = false;
  return o;
}

// Moments of the thresholded image, as the sensor takes them.
struct Blob {
  double area = 0, cx = 0, cy = 0, mu20 = 0, mu02 = 0, mu11 = 0;
  double ratio() const {  // eigenvalue ratio of the second moments, >= 1
    const double tr = mu20 + mu02, det = mu20 * mu02 - mu11 * mu11;
    const double d = std::sqrt(std::max(0.0, tr * tr / 4 - det));
    return (tr / 2 + d) / (tr / 2 - d);
  }
  double angle() const { return 0.5 * std::atan2(2 * mu11, mu20 - mu02); }
};
Blob blob(const cv::Mat& img, int threshold) {
  Blob b;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (img.at<std::uint8_t>(y, x) > threshold) {
        b.area += 1;
        sx += x, sy += y, sxx += double(x) * x, syy += double(y) * y, sxy += double(x) * y;
      }
  if (b.area == 0) return b;
  b.cx = sx / b.area, b.cy = sy / b.area;
  b.mu20 = sxx / b.area - b.cx * b.cx, b.mu02 = syy / b.area - b.cy * b.cy, b.mu11 = sxy / b.area - b.cx * b.cy;
  return b;
}
// Midway between the background and the darkest (ambient-only) ball pixel.
int threshold_of(const RenderOptions& o) {
  return static_cast<int>(o.background_dn + 0.5 * o.ambient * (o.ball_dn - o.background_dn));
}

TEST(BallRenderer, StillBallCentroidIsItsProjectedCentre) {
  const CameraRig rig = make_juggle_rig();
  BallRenderer r(rig, clean(), 1);
  cv::Mat img;
  for (int c = 0; c < 2; ++c) {
    const PinholeCamera& cam = rig.camera(c);
    // The image centre and points near the corners, where distortion and
    // obliquity are largest, at the juggling distance.
    for (const Eigen::Vector2d& px : {Eigen::Vector2d(640, 512), Eigen::Vector2d(90, 80), Eigen::Vector2d(1190, 950),
                                      Eigen::Vector2d(1200, 70), Eigen::Vector2d(333.3, 777.7)}) {
      const Ray ray = cam.back_project(px);
      const Eigen::Vector3d p = ray.origin + 2.4 * ray.direction;
      const JuggleScenario s = scene_of({still(p)});
      r.render(s, c, 0, 0.0, 0.0, img);
      const Blob b = blob(img, threshold_of(r.options()));
      const Eigen::Vector2d truth = *cam.project(p);
      ASSERT_GT(b.area, 500) << "a 70 mm ball at 2.4 m is ~32 px across";
      EXPECT_NEAR(b.cx, truth.x(), 0.3) << cam.name << " at " << px.transpose();
      EXPECT_NEAR(b.cy, truth.y(), 0.3) << cam.name << " at " << px.transpose();
      const auto proj = r.project(s, c, 0.0);
      EXPECT_NEAR((proj[0].pixel - truth).norm(), 0.0, 1e-9);
      EXPECT_TRUE(proj[0].in_view);
      if ((px - Eigen::Vector2d(640, 512)).norm() > 1.0) continue;
      // On the axis the image is the round disc the focal length predicts.
      // (Towards the corners perspective stretches it radially, by up to
      // 1/cos of the ray's angle, about 1.25 here: that is right, not a bug.)
      EXPECT_LT(b.ratio(), 1.05) << "a still ball on the axis is round";
      const double radius_px = cam.focal_px() * kRadius / 2.4;
      EXPECT_NEAR(b.area, M_PI * radius_px * radius_px, 0.08 * M_PI * radius_px * radius_px);
      EXPECT_NEAR(proj[0].radius_px, radius_px, 0.03 * radius_px);
    }
  }
}

TEST(BallRenderer, MotionBlurElongatesAlongTheMotion) {
  const CameraRig rig = make_juggle_rig();
  BallRenderer r(rig, clean(), 1);
  const PinholeCamera& cam = rig.camera(0);
  const Eigen::Vector3d p(0.05, 0.0, 1.0);
  cv::Mat img;
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(6.0, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 7.0), Eigen::Vector3d(4.0, 0.0, -4.0)}) {
    const JuggleScenario s = scene_of({moving(p, v)});
    const double exposure = 0.008;
    const RenderStats st = r.render(s, 0, 0, -0.5 * exposure, exposure, img);
    const Blob b = blob(img, threshold_of(r.options()));
    const Eigen::Vector2d a = *cam.project(p - 0.5 * exposure * v), e = *cam.project(p + 0.5 * exposure * v);
    const Eigen::Vector2d mid = *cam.project(p);
    const double streak_px = (e - a).norm();
    ASSERT_GT(streak_px, 15.0);
    EXPECT_GE(st.samples, std::min<double>(r.options().max_samples, streak_px / r.options().blur_step_px))
        << "enough sub-exposures for a smooth streak";
    EXPECT_GT(b.ratio(), 1.4) << "blurred along " << v.transpose();
    double err = std::abs(b.angle() - std::atan2(e.y() - a.y(), e.x() - a.x()));
    err = std::min(err, M_PI - err);  // an axis, not a direction
    EXPECT_LT(err, 2.0 * M_PI / 180.0) << v.transpose();
    // The thresholded centroid of a streak leans towards the lamp (the lit
    // side's partial-coverage pixels pass the threshold sooner than the
    // shaded side's), as in a real camera: about 1-2 px at 8 ms here.
    EXPECT_NEAR(b.cx, mid.x(), 2.0);
    EXPECT_NEAR(b.cy, mid.y(), 2.0);
  }
}

// A blurred ball's centroid must not depend on which way it moves: the
// sub-pixel sample offsets are an anti-aliasing pattern, not a function of
// time. (When sub-exposure k took offset k mod 4 in every pixel, the offset
// drifted with time inside each group of four, and the centroid at the
// tracker's support threshold leaned along the motion by 0.10-0.13 px: an
// error that flips sign at the top of every flight, which no filter
// averages away.)
TEST(BallRenderer, BlurredCentroidDoesNotDependOnTheDirectionOfMotion) {
  const CameraRig rig = make_juggle_rig();
  BallRenderer r(rig, clean(), 1);
  const PinholeCamera& cam = rig.camera(0);
  const double exposure = 0.004;
  cv::Mat img;
  // One binary centroid has a sampling error of its own (up to 0.1 px, with
  // the ball's sub-pixel position): the lean is what remains on average
  // over positions. Thresholds: vigil stereo's support and main ones, at
  // 10 and 26 grey levels above the background.
  for (int threshold : {24, 40}) {
    for (const Eigen::Vector3d& v : {Eigen::Vector3d(0.0, 0.0, 4.0), Eigen::Vector3d(0.0, 0.0, 6.0), Eigen::Vector3d(3.0, 0.0, 0.0)}) {
      const int positions = 24;
      double lean_px = 0.0;
      for (int i = 0; i < positions; ++i) {
        const Eigen::Vector3d p(0.05 + 0.00037 * i, 0.0, 0.9 + 0.00023 * i);
        Eigen::Vector2d centroid[2];
        for (int dir = 0; dir < 2; ++dir) {
          const JuggleScenario s = scene_of({moving(p, dir == 0 ? v : Eigen::Vector3d(-v))});
          r.render(s, 0, 0, -0.5 * exposure, exposure, img);
          const Blob b = blob(img, threshold);
          ASSERT_GT(b.area, 300);
          centroid[dir] = {b.cx, b.cy};
        }
        // Half the difference of the two directions, along the motion.
        const Eigen::Vector2d along = (*cam.project(p + 0.001 * v) - *cam.project(p)).normalized();
        lean_px += 0.5 * (centroid[0] - centroid[1]).dot(along) / positions;
      }
      EXPECT_LT(std::abs(lean_px), 0.04) << "threshold " << threshold << ", v " << v.transpose();
    }
  }
}

TEST(BallRenderer, NoiseHasTheRequestedSigmaAndDependsOnlyOnSeedCameraAndFrame) {
  JuggleRigOptions small;
  small.width_px = 320;
  small.height_px = 256;
  const CameraRig rig = make_juggle_rig(small);
  for (double sigma : {2.0, 5.0}) {
    RenderOptions o = clean();
    o.noise_sigma_dn = sigma;
    BallRenderer r(rig, o, 7);
    const JuggleScenario empty = scene_of({lost()});
    cv::Mat img;
    r.render(empty, 1, 3, 0.0, 0.004, img);
    cv::Scalar mean, dev;
    cv::meanStdDev(img, mean, dev);
    EXPECT_NEAR(mean[0], o.background_dn, 0.05) << sigma;
    // Rounding to integers adds 1/12 DN^2 of variance.
    EXPECT_NEAR(dev[0], std::sqrt(sigma * sigma + 1.0 / 12.0), 0.015 * sigma) << sigma;
  }
  // Inside a ball the noise is the same: two frames of a still ball differ
  // by noise of sigma sqrt 2.
  RenderOptions o = clean();
  o.noise_sigma_dn = 3.0;
  BallRenderer r(rig, o, 7);
  const JuggleScenario s = scene_of({still(Eigen::Vector3d(0.0, 0.0, 0.9))});
  cv::Mat f5, f6, f5_again, other;
  r.render(s, 0, 5, 0.0, 0.004, f5);
  r.render(s, 0, 6, 0.0, 0.004, f6);
  r.render(s, 1, 5, 0.0, 0.004, other);
  r.render(s, 0, 5, 0.0, 0.004, f5_again);
  EXPECT_EQ(cv::norm(f5, f5_again, cv::NORM_INF), 0.0) << "the same frame, the same bytes";
  EXPECT_GT(cv::norm(f5, f6, cv::NORM_INF), 0.0);
  BallRenderer r_again(rig, o, 7);
  cv::Mat f5_new;
  r_again.render(s, 0, 5, 0.0, 0.004, f5_new);
  EXPECT_EQ(cv::norm(f5, f5_new, cv::NORM_INF), 0.0) << "a new renderer with the seed agrees";
  const Blob b = blob(f5, threshold_of(o) + 10);
  ASSERT_GT(b.area, 20);
  const int x0 = static_cast<int>(b.cx) - 2, y0 = static_cast<int>(b.cy) - 2;
  cv::Mat d;
  cv::subtract(f5(cv::Rect(x0, y0, 5, 5)), f6(cv::Rect(x0, y0, 5, 5)), d, cv::noArray(), CV_32F);
  cv::Scalar m, dev;
  cv::meanStdDev(d, m, dev);
  EXPECT_GT(dev[0], 0.5 * 3.0 * std::sqrt(2.0));
  EXPECT_LT(dev[0], 1.6 * 3.0 * std::sqrt(2.0));
}

TEST(BallRenderer, TheNearerBallHidesTheFartherOne) {
  const CameraRig rig = make_juggle_rig();
  BallRenderer r(rig, clean(), 1);
  const PinholeCamera& cam = rig.camera(0);
  const Ray ray = cam.back_project({600.0, 500.0});
  const Eigen::Vector3d near = ray.origin + 2.1 * ray.direction, far = ray.origin + 2.5 * ray.direction;
  const JuggleScenario both = scene_of({still(far), still(near)}), alone = scene_of({lost(), still(near)});
  cv::Mat a, b;
  r.render(both, 0, 0, 0.0, 0.0, a);
  r.render(alone, 0, 0, 0.0, 0.0, b);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << "the far ball is entirely behind the near one";
  const auto p = r.project(both, 0, 0.0);
  EXPECT_TRUE(p[0].occluded);
  EXPECT_TRUE(p[0].merged);
  EXPECT_FALSE(p[1].occluded);
  EXPECT_TRUE(p[1].merged);
  EXPECT_GT(p[0].depth_m, p[1].depth_m);
  // Camera 1, a metre aside, sees two separate balls.
  const auto q = r.project(both, 1, 0.0);
  EXPECT_FALSE(q[0].merged);
  EXPECT_FALSE(q[0].occluded);
  cv::Mat c1;
  r.render(both, 1, 0, 0.0, 0.0, c1);
  for (const BallProjection& pr : q)
    EXPECT_GT(c1.at<std::uint8_t>(static_cast<int>(std::lround(pr.pixel.y())), static_cast<int>(std::lround(pr.pixel.x()))),
              threshold_of(r.options()));
}

TEST(BallRenderer, DistractorsAreSmallBrightSpotsAndOneMoves) {
  const CameraRig rig = make_juggle_rig();
  RenderOptions o = clean();
  o.static_spots = 3;
  o.moving_spot = true;
  BallRenderer r(rig, o, 4);
  ASSERT_EQ(r.spots(0).size(), 4u);
  const JuggleScenario empty = scene_of({lost()});
  cv::Mat img;
  r.render(empty, 0, 0, 0.0, 0.0, img);
  for (const ImageSpot& sp : r.spots(0)) {
    const Eigen::Vector2d c = sp.at(0.0);
    const int x = static_cast<int>(std::lround(c.x())), y = static_cast<int>(std::lround(c.y()));
    if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
    EXPECT_GT(img.at<std::uint8_t>(y, x), o.background_dn + 0.5 * sp.peak_dn);
  }
  // Small: far fewer bright pixels than one ball.
  EXPECT_LT(blob(img, threshold_of(o)).area, 4 * 60);
  EXPECT_GT((r.spots(0).back().at(1.0) - r.spots(0).back().at(0.0)).norm(), 5.0);
  EXPECT_NE(r.spots(0)[0].centre_px, r.spots(1)[0].centre_px) << "each camera has its own glints";
}

TEST(BallRenderer, ABallOutOfTheImageIsReportedAndNotDrawn) {
  const CameraRig rig = make_juggle_rig();
  BallRenderer r(rig, clean(), 1);
  const JuggleScenario s = scene_of({still(Eigen::Vector3d(0.0, 0.0, 2.6))});  // above the view's top
  cv::Mat img;
  r.render(s, 0, 0, 0.0, 0.0, img);
  EXPECT_EQ(blob(img, threshold_of(r.options())).area, 0);
  const auto p = r.project(s, 0, 0.0);
  EXPECT_TRUE(p[0].present);
  EXPECT_TRUE(p[0].in_front);
  EXPECT_FALSE(p[0].in_view);
  EXPECT_LT(p[0].pixel.y(), 0.0) << "the pixel is still given, above the image";
}

TEST(BallRenderer, BadOptionsAreRefused) {
  RenderOptions o;
  o.ball_dn = 10.0;
  EXPECT_THROW(BallRenderer(make_juggle_rig(), o, 1), std::invalid_argument);
  o = RenderOptions{};
  o.min_samples = 0;
  EXPECT_THROW(BallRenderer(make_juggle_rig(), o, 1), std::invalid_argument);
}

}  // namespace
}  // namespace vigil::sim
