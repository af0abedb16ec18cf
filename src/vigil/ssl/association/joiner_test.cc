#include "vigil/ssl/association/joiner.h"

#include "vigil/ssl/association/camera_registry.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

namespace vigil {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kT = 1.0;  // the instant every test joins at

struct CameraAt {
  int id;
  double x, y;
};

// A registry with calibrated cameras at (x, y, 4 m), each of which sent an
// empty frame at kT (so all are active).
CameraRegistry calibrated(const std::vector<CameraAt>& cams, CameraRegistryOptions o = {}) {
  CameraRegistry reg(o);
  FieldGeometry g;
  for (const CameraAt& c : cams) g.cameras.push_back({c.id, Eigen::Vector3d(c.x, c.y, 4.0)});
  reg.set_calibration(g);
  for (const CameraAt& c : cams) {
    CameraFrame f;
    f.camera_id = c.id;
    f.t_capture_s = kT;
    reg.observe(reg.slot_of(c.id), f);
  }
  return reg;
}

CameraFrame frame_of(int camera_id, std::vector<BallDetection> balls, std::vector<RobotDetection> robots = {}) {
  CameraFrame f;
  f.camera_id = camera_id;
  f.t_capture_s = kT;
  f.balls = std::move(balls);
  f.robots = std::move(robots);
  return f;
}

BallDetection ball_at(double x, double y, double z = kNaN) {
  BallDetection b;
  b.p_F_m = Eigen::Vector2d(x, y);
  b.z_m = z;
  return b;
}

RobotDetection robot_at(Team team, int id, double x, double y, double theta) {
  RobotDetection r;
  r.team = team;
  r.id = id;
  r.p_F_m = Eigen::Vector2d(x, y);
  r.orientation_rad = theta;
  return r;
}

JoinedStep join(CameraRegistry& reg, const std::vector<CameraFrame>& frames, JoinerOptions o = {}) {
  std::vector<SlottedFrame> slotted;
  for (const CameraFrame& f : frames) slotted.push_back({&f, reg.slot_of(f.camera_id)});
  JoinedStep out;
  out.balls.push_back({});  // join_frames clears what was there
  join_frames(slotted, reg, o, out);
  return out;
}

// Two cameras left and right of the centre line: the duty zones meet at x = 0.
const std::vector<CameraAt> kLeftRight = {{0, -3.0, 0.0}, {1, 3.0, 0.0}};

// --- duty zones --------------------------------------------------------------

TEST(DutyZones, InsideIsMaxConfidenceOutsideDecaysWithDistance) {
  CameraRegistryOptions o;
  o.max_confidence = 0.9;
  o.alpha_per_m = 10.0;
  CameraRegistry reg = calibrated(kLeftRight, o);
  const int left = reg.find_slot(0), right = reg.find_slot(1);
  EXPECT_EQ(reg.duty_confidence(left, {-1.0, 2.0}, kT), 0.9);
  EXPECT_EQ(reg.duty_confidence(left, {-0.001, -4.0}, kT), 0.9);
  EXPECT_EQ(reg.duty_confidence(right, {2.0, 4.0}, kT), 0.9);
  // 0.05 m and 0.2 m across the centre line, anywhere along it.
  EXPECT_NEAR(reg.duty_confidence(right, {-0.05, 2.0}, kT), std::exp(-0.5), 1e-12);
  EXPECT_NEAR(reg.duty_confidence(right, {-0.05, -3.0}, kT), std::exp(-0.5), 1e-12);
  EXPECT_NEAR(reg.duty_confidence(left, {0.2, 0.0}, kT), std::exp(-2.0), 1e-12);
}

TEST(DutyZones, DistanceOutsideAnObliqueBisector) {
  // Cameras at (0, 0) and (4, 2): the bisector passes through (2, 1) with
  // normal (2, 1) / sqrt(5). p = (2.1, 1.0) is (0.1, 0) . (2, 1) / sqrt(5)
  // = 0.2 / sqrt(5) beyond it, on camera B's side.
  CameraRegistry reg = calibrated({{5, 0.0, 0.0}, {6, 4.0, 2.0}});
  const Eigen::Vector2d p(2.1, 1.0);
  const double d = 0.2 / std::sqrt(5.0);
  EXPECT_NEAR(reg.duty_confidence(reg.find_slot(5), p, kT), std::exp(-10.0 * d), 1e-12);
  EXPECT_EQ(reg.duty_confidence(reg.find_slot(6), p, kT), 1.0);
  // A point on B's side, further out: d = (p - (2, 1)) . (2, 1) / sqrt(5).
  const Eigen::Vector2d q(2.0, 1.3);
  EXPECT_NEAR(reg.duty_confidence(reg.find_slot(5), q, kT), std::exp(-10.0 * 0.3 / std::sqrt(5.0)), 1e-12);
}

// Six cameras in a 3 x 2 grid over a 12 m x 9 m field, with ids that are
// neither contiguous nor in slot order.
const std::vector<CameraAt> kSixCameras = {{41, 4.0, 2.25},  {3, -4.0, -2.25}, {99, 0.0, 2.25},
                                           {7, 0.0, -2.25}, {40, 4.0, -2.25}, {12, -4.0, 2.25}};

TEST(DutyZones, SixCamerasWithArbitraryIdsAreVoronoiCells) {
  CameraRegistry reg = calibrated(kSixCameras);
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> x(-6.3, 6.3), y(-4.8, 4.8);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d p(x(rng), y(rng));
    // The nearest centre, by brute force.
    int nearest = -1;
    double best = 1e9;
    for (const CameraAt& c : kSixCameras) {
      const double d = (p - Eigen::Vector2d(c.x, c.y)).norm();
      if (d < best) best = d, nearest = c.id;
    }
    int full = 0;
    for (const CameraAt& c : kSixCameras) {
      const double conf = reg.duty_confidence(reg.find_slot(c.id), p, kT);
      if (c.id == nearest) {
        EXPECT_EQ(conf, 1.0) << "camera " << c.id << " at " << p.transpose();
      } else {
        EXPECT_LT(conf, 1.0) << "camera " << c.id << " at " << p.transpose();
      }
      full += conf == 1.0;
    }
    EXPECT_EQ(full, 1) << p.transpose();
  }
  // The cell of camera 41 (centre (4, 2.25)) is x >= 2, y >= 0. From
  // (1.9, 1.0) it is 0.1 m away, across the single bisector x = 2.
  EXPECT_NEAR(reg.duty_confidence(reg.find_slot(41), {1.9, 1.0}, kT), std::exp(-1.0), 1e-12);
  // From (3.0, -0.15) it is 0.15 m away, across y = 0.
  EXPECT_NEAR(reg.duty_confidence(reg.find_slot(41), {3.0, -0.15}, kT), std::exp(-1.5), 1e-12);
}

TEST(DutyZones, InactiveCamerasDoNotClaimAZone) {
  CameraRegistry reg = calibrated(kLeftRight);
  // One second later camera 1 has gone silent (inactive_after_s = 1):
  // camera 0 is on duty everywhere.
  CameraFrame f;
  f.camera_id = 0;
  f.t_capture_s = kT + 1.5;
  reg.observe(reg.find_slot(0), f);
  EXPECT_EQ(reg.duty_confidence(reg.find_slot(0), {2.0, 0.0}, kT + 1.5), 1.0);
  EXPECT_LT(reg.duty_confidence(reg.find_slot(0), {2.0, 0.0}, kT), 1.0);
}

TEST(DutyZones, LearnedCentresWithoutCalibration) {
  CameraRegistryOptions o;
  o.min_detections_for_coverage = 30;
  CameraRegistry reg(o);
  const int a = reg.slot_of(8), b = reg.slot_of(9);
  // Camera 8 sees balls in a ring around (-3, 0), camera 9 around (3, 0.5):
  // learned centres are the means of what they saw.
  auto feed = [&](int slot, int id, double cx, double cy, int n) {
    CameraFrame f;
    f.camera_id = id;
    f.t_capture_s = kT;
    for (int k = 0; k < n; ++k) {
      const double phi = 2.0 * 3.14159265358979 * k / 29.0;
      f.balls.push_back(ball_at(cx + std::cos(phi), cy + std::sin(phi)));
    }
    reg.observe(slot, f);
  };
  feed(a, 8, -3.0, 0.0, 29);
  feed(b, 9, 3.0, 0.5, 29);
  // 29 detections each: no centres yet, every camera is on duty everywhere.
  EXPECT_EQ(reg.duty_confidence(a, {2.5, 0.0}, kT), 1.0);
  EXPECT_EQ(reg.duty_confidence(b, {-2.5, 0.0}, kT), 1.0);
  // The 30th detection of each (at the ring's first point again, so the
  // means move by (1, 0) / 30).
  feed(a, 8, -3.0, 0.0, 1);
  feed(b, 9, 3.0, 0.5, 1);
  const Eigen::Vector2d ca = Eigen::Vector2d(-3.0, 0.0) + Eigen::Vector2d(1.0, 0.0) / 30.0;
  const Eigen::Vector2d cb = Eigen::Vector2d(3.0, 0.5) + Eigen::Vector2d(1.0, 0.0) / 30.0;
  EXPECT_FALSE(reg.camera(a).calibrated);
  const Eigen::Vector2d p(0.5, 0.0);
  const Eigen::Vector2d n = (cb - ca).normalized();
  const double d = (p - 0.5 * (ca + cb)).dot(n);  // positive: beyond the bisector
  ASSERT_GT(d, 0.0);
  EXPECT_NEAR(reg.duty_confidence(a, p, kT), std::exp(-10.0 * d), 1e-9);
  EXPECT_EQ(reg.duty_confidence(b, p, kT), 1.0);
}

// --- joining ------------------------------------------------------------------

TEST(Joiner, InstantIsTheMeanCaptureTimeInAnyOrder) {
  CameraRegistry reg = calibrated(kSixCameras);
  std::vector<CameraFrame> frames = {frame_of(3, {}), frame_of(7, {}), frame_of(99, {})};
  frames[0].t_capture_s = kT - 0.001;
  frames[1].t_capture_s = kT + 0.0025;
  frames[2].t_capture_s = kT + 0.0015;
  const double mean = kT + 0.001;  // (-1 + 2.5 + 1.5) / 3 ms
  EXPECT_NEAR(join(reg, frames).t_s, mean, 1e-12);
  std::swap(frames[0], frames[2]);
  EXPECT_NEAR(join(reg, frames).t_s, mean, 1e-12);
  EXPECT_EQ(join(reg, {}).t_s, 0.0);
  EXPECT_EQ(join(reg, frames).camera_mask,
            (1u << reg.find_slot(3)) | (1u << reg.find_slot(7)) | (1u << reg.find_slot(99)));
}

TEST(Joiner, OneBallSeenByTwoCamerasIsOneWeightedObservation) {
  CameraRegistry reg = calibrated(kLeftRight);
  // Left sees it at x = -0.05 (its own zone, C = 1); right at x = -0.04,
  // 0.04 m outside its zone: C = exp(-0.4).
  const JoinedStep s = join(reg, {frame_of(0, {ball_at(-0.05, 1.0)}), frame_of(1, {ball_at(-0.04, 1.01, 0.1)})});
  EXPECT_EQ(s.t_s, kT);
  ASSERT_EQ(s.balls.size(), 1u);
  const double w0 = 1.0, w1 = std::exp(-0.4);
  const JoinedBall& b = s.balls[0];
  EXPECT_NEAR(b.weight, w0 + w1, 1e-12);
  EXPECT_NEAR(b.p_F_m.x(), (w0 * -0.05 + w1 * -0.04) / (w0 + w1), 1e-12);
  EXPECT_NEAR(b.p_F_m.y(), (w0 * 1.0 + w1 * 1.01) / (w0 + w1), 1e-12);
  EXPECT_EQ(b.z_m, 0.1) << "the height comes from the camera that had one";
  const std::uint32_t both = (1u << reg.find_slot(0)) | (1u << reg.find_slot(1));
  EXPECT_EQ(b.camera_mask, both);
  EXPECT_EQ(s.camera_mask, both);
}

TEST(Joiner, BallsBeyondJoinRadiusStaySeparate) {
  CameraRegistry reg = calibrated(kLeftRight);
  JoinerOptions o;
  o.ball_join_radius_m = 0.08;
  const JoinedStep s = join(reg, {frame_of(0, {ball_at(-0.05, 1.0)}), frame_of(1, {ball_at(0.04, 1.0)})}, o);
  EXPECT_EQ(s.balls.size(), 2u) << "0.09 m apart";
}

TEST(Joiner, TwoBallsFromTheSameCameraStayTwo) {
  CameraRegistry reg = calibrated(kLeftRight);
  // 3 cm apart, well inside the 8 cm join radius.
  JoinedStep s = join(reg, {frame_of(0, {ball_at(-1.0, 0.0), ball_at(-1.03, 0.0)})});
  ASSERT_EQ(s.balls.size(), 2u);
  EXPECT_EQ(s.balls[0].weight, 1.0);
  EXPECT_EQ(s.balls[1].weight, 1.0);
  // A second camera's view of the first ball joins that one only (the
  // nearest), leaving the second alone.
  s = join(reg, {frame_of(0, {ball_at(-1.0, 0.0), ball_at(-1.03, 0.0)}), frame_of(1, {ball_at(-0.995, 0.0)})});
  ASSERT_EQ(s.balls.size(), 2u);
  EXPECT_EQ(s.balls[0].camera_mask, 3u);
  EXPECT_EQ(s.balls[1].camera_mask, 1u);
  EXPECT_EQ(s.balls[1].p_F_m, Eigen::Vector2d(-1.03, 0.0));
}

TEST(Joiner, RobotsJoinByTeamAndIdWithCircularMeanOrientation) {
  CameraRegistry reg = calibrated(kLeftRight);
  // On the centre line both cameras have C = 1: the mean of 3.0 and -3.0
  // rad on the circle is pi, not 0.
  const JoinedStep s = join(reg, {frame_of(0, {}, {robot_at(Team::kYellow, 4, 0.0, 1.0, 3.0),
                                                   robot_at(Team::kBlue, 4, 0.0, 1.05, 0.5)}),
                                  frame_of(1, {}, {robot_at(Team::kYellow, 4, 0.0, 1.02, -3.0),
                                                   robot_at(Team::kYellow, 5, 0.0, 1.01, 0.0)})});
  ASSERT_EQ(s.robots.size(), 3u);
  const JoinedRobot* y4 = nullptr;
  for (const JoinedRobot& r : s.robots)
    if (r.team == Team::kYellow && r.id == 4) y4 = &r;
  ASSERT_NE(y4, nullptr);
  EXPECT_NEAR(y4->weight, 2.0, 1e-12);
  EXPECT_NEAR(y4->p_F_m.y(), 1.01, 1e-12);
  EXPECT_NEAR(std::abs(y4->orientation_rad), 3.14159265358979323846, 1e-12);
  EXPECT_EQ(y4->camera_mask, 3u);
  for (const JoinedRobot& r : s.robots) {
    if (&r == y4) continue;
    EXPECT_EQ(r.weight, 1.0) << "blue 4 and yellow 5 are other robots";
    EXPECT_EQ(std::popcount(r.camera_mask), 1);
  }
}

TEST(Joiner, CircularMeanWithUnequalWeightsAcrossPi) {
  CameraRegistry reg = calibrated(kLeftRight);
  // Left at x = -0.02: C = 1 ; right sees it at x = -0.03: C = exp(-0.3).
  // Angles 3.0 and -2.9 (= 3.0 + delta, delta = 2 pi - 5.9). Rotating so
  // that the first is at 0, the weighted resultant points at
  // atan2(w sin delta, 1 + w cos delta).
  const JoinedStep s = join(reg, {frame_of(0, {}, {robot_at(Team::kBlue, 1, -0.02, 0.0, 3.0)}),
                                  frame_of(1, {}, {robot_at(Team::kBlue, 1, -0.03, 0.0, -2.9)})});
  ASSERT_EQ(s.robots.size(), 1u);
  const double w = std::exp(-0.3), delta = 2.0 * 3.14159265358979323846 - 5.9;
  const double want = 3.0 + std::atan2(w * std::sin(delta), 1.0 + w * std::cos(delta)) - 2.0 * 3.14159265358979323846;
  EXPECT_NEAR(s.robots[0].orientation_rad, want, 1e-12);
  EXPECT_NEAR(s.robots[0].p_F_m.x(), (-0.02 - 0.03 * w) / (1.0 + w), 1e-12);
}

TEST(Joiner, MissingOrientationTakesTheOtherCamerasOne) {
  CameraRegistry reg = calibrated(kLeftRight);
  for (bool nan_first : {true, false}) {
    const double a = nan_first ? kNaN : 1.0, b = nan_first ? 1.0 : kNaN;
    const JoinedStep s = join(reg, {frame_of(0, {}, {robot_at(Team::kBlue, 2, 0.0, 0.0, a)}),
                                    frame_of(1, {}, {robot_at(Team::kBlue, 2, 0.01, 0.0, b)})});
    ASSERT_EQ(s.robots.size(), 1u);
    EXPECT_EQ(s.robots[0].orientation_rad, 1.0) << "nan_first " << nan_first;
  }
}

TEST(Joiner, RobotsBeyondJoinRadiusStaySeparate) {
  CameraRegistry reg = calibrated(kLeftRight);
  const JoinedStep s = join(reg, {frame_of(0, {}, {robot_at(Team::kBlue, 2, -0.1, 0.0, 0.0)}),
                                  frame_of(1, {}, {robot_at(Team::kBlue, 2, 0.1, 0.0, 0.0)})});
  EXPECT_EQ(s.robots.size(), 2u) << "0.2 m apart, radius 0.15 m";
}

TEST(Joiner, WithoutFusionTheMostConfidentWins) {
  CameraRegistry reg = calibrated(kLeftRight);
  JoinerOptions o;
  o.fuse = false;
  // The left camera (C = 1) against the right one (C = exp(-0.4)), in
  // either order.
  const CameraFrame left = frame_of(0, {ball_at(-0.05, 1.0)}, {robot_at(Team::kYellow, 0, -0.05, 2.0, 0.2)});
  const CameraFrame right = frame_of(1, {ball_at(-0.04, 1.01)}, {robot_at(Team::kYellow, 0, -0.04, 2.01, 0.3)});
  for (bool left_first : {true, false}) {
    SCOPED_TRACE(left_first);
    const JoinedStep s = join(reg, left_first ? std::vector{left, right} : std::vector{right, left}, o);
    ASSERT_EQ(s.balls.size(), 1u);
    EXPECT_EQ(s.balls[0].p_F_m, Eigen::Vector2d(-0.05, 1.0));
    EXPECT_EQ(s.balls[0].weight, 1.0);
    EXPECT_EQ(s.balls[0].camera_mask, 3u);
    ASSERT_EQ(s.robots.size(), 1u);
    EXPECT_EQ(s.robots[0].p_F_m, Eigen::Vector2d(-0.05, 2.0));
    EXPECT_EQ(s.robots[0].orientation_rad, 0.2);
    EXPECT_EQ(s.robots[0].weight, 1.0);
  }
}

TEST(Joiner, SixCamerasBallOnACornerOfFourZones) {
  // A ball at (2, 0) is on the corner of the zones of cameras 99, 41, 7
  // and 40; each of them sees it with a little noise at C = 1 or close.
  CameraRegistry reg = calibrated(kSixCameras);
  std::vector<CameraFrame> frames = {frame_of(99, {ball_at(1.999, 0.001)}), frame_of(41, {ball_at(2.001, 0.002)}),
                                     frame_of(7, {ball_at(1.998, -0.001)}), frame_of(40, {ball_at(2.002, -0.002)}),
                                     frame_of(3, {}), frame_of(12, {})};
  const JoinedStep s = join(reg, frames);
  ASSERT_EQ(s.balls.size(), 1u);
  EXPECT_NEAR(s.balls[0].p_F_m.x(), 2.0, 0.002);
  EXPECT_NEAR(s.balls[0].p_F_m.y(), 0.0, 0.002);
  EXPECT_GT(s.balls[0].weight, 3.9);
  EXPECT_LE(s.balls[0].weight, 4.0);
  std::uint32_t seen = 0;
  for (int id : {99, 41, 7, 40}) seen |= 1u << reg.find_slot(id);
  EXPECT_EQ(s.balls[0].camera_mask, seen);
  EXPECT_EQ(std::popcount(s.camera_mask), 6);
}

}  // namespace
}  // namespace vigil
