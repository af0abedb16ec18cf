// The simulator is the test bench: it must be deterministic, and its noise
// and loss must be what was asked for, or every accuracy figure built on it
// means nothing.
#include "vigil/ssl/sim/ssl_scenario.h"

#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>

namespace vigil::sim {
namespace {

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(SslScenario, TheSameSeedGivesAByteIdenticalLog) {
  const auto dir = vigil::testing::temp_dir("sim_determinism");
  std::vector<std::string> logs;
  for (const char* name : {"a", "b", "c"}) {
    const std::string out = (dir / (std::string(name) + ".log")).string();
    const std::string seed = std::string(name) == "c" ? "8" : "7";
    vigil::testing::Child sim({vigil::testing::vigil_binary(), "sim", "match", "--seed", seed, "--duration", "3",
                               "--out", out, "--quiet"});
    ASSERT_EQ(sim.wait_exit(std::chrono::milliseconds(20000)), 0) << sim.output();
    logs.push_back(read_file(out));
  }
  ASSERT_GT(logs[0].size(), 10000u);
  EXPECT_EQ(logs[0], logs[1]);
  EXPECT_NE(logs[0], logs[2]) << "another seed, another match";
  EXPECT_EQ(read_file(dir / "a.sim_ball.csv"), read_file(dir / "b.sim_ball.csv"));
}

// The models of the cameras by id, as the geometry publishes them.
std::map<int, SslCameraModel> cameras_of(const SimOutput& s) {
  std::map<int, SslCameraModel> m;
  for (const CameraCalibration& c : s.geometry.cameras) m.emplace(c.camera_id, SslCameraModel(*c.model));
  return m;
}

// Noise is asked for in mm below a camera and added in pixels; measured
// where it is added, it must be exactly what pixel_noise_px says.
TEST(SslScenario, PixelNoiseHasTheRequestedDeviation) {
  ScenarioOptions o = scenario("passes", 3, 20.0);
  o.noise_xy_m = 0.004;
  o.capture_jitter_s = 0.0;  // detections and truth at the same instant
  const SimOutput s = run_scenario(o);
  const auto cams = cameras_of(s);
  double sum2 = 0;
  std::size_t n = 0;
  for (const SimPacket& p : s.packets) {
    const SslCameraModel& cam = cams.at(p.frame.camera_id);
    const double sigma_px = pixel_noise_px(o, cam, o.robot_height_m);
    const auto [lo, hi] = s.truth.robots_at(p.frame.t_capture_s, 1e-6);
    for (const RobotDetection& d : p.frame.robots) {
      for (std::size_t i = lo; i < hi; ++i) {
        const RobotTruth& t = s.truth.robots[i];
        if (t.team != d.team || t.id != d.id) continue;
        const Eigen::Vector2d seen = *cam.project({d.p_F_m.x(), d.p_F_m.y(), o.robot_height_m});
        const Eigen::Vector2d truth = *cam.project({t.p_m.x(), t.p_m.y(), o.robot_height_m});
        sum2 += (seen - truth).squaredNorm() / (sigma_px * sigma_px);
        n += 2;
      }
    }
  }
  ASSERT_GT(n, 10000u);
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(n)), 1.0, 0.03);
}

// On the ground, that is the requested deviation straight below a camera,
// and more further out (longer, slanted rays), as in real vision.
TEST(SslScenario, GroundNoiseIsTheRequestedMillimetresBelowEachCamera) {
  ScenarioOptions o = scenario("passes", 3, 60.0);
  o.noise_xy_m = 0.004;
  o.capture_jitter_s = 0.0;
  const SimOutput s = run_scenario(o);
  const auto cams = cameras_of(s);
  double below2 = 0, all2 = 0;
  std::size_t below = 0, all = 0;
  for (const SimPacket& p : s.packets) {
    const Eigen::Vector3d centre = cams.at(p.frame.camera_id).centre_F_m();
    const auto [lo, hi] = s.truth.robots_at(p.frame.t_capture_s, 1e-6);
    for (const RobotDetection& d : p.frame.robots) {
      for (std::size_t i = lo; i < hi; ++i) {
        const RobotTruth& t = s.truth.robots[i];
        if (t.team != d.team || t.id != d.id) continue;
        const double e2 = (d.p_F_m - t.p_m).squaredNorm();
        all2 += e2;
        all += 2;
        if ((t.p_m - centre.head<2>()).norm() < 0.5) {
          below2 += e2;
          below += 2;
        }
      }
    }
  }
  ASSERT_GT(below, 1000u);
  EXPECT_NEAR(std::sqrt(below2 / static_cast<double>(below)), 0.004, 0.0002);
  const double rms_all = std::sqrt(all2 / static_cast<double>(all));
  EXPECT_GT(rms_all, 0.004 * 1.05);
  EXPECT_LT(rms_all, 0.004 * 2.0);
}

// SSL-Vision puts a ball where the camera's ray through it meets the plane
// z = ball radius; in the air, that is beyond the ball, and a different
// place for every camera (what makes chips detectable).
TEST(SslScenario, AFlyingBallIsSeenWhereEachCamerasRayMeetsTheBallPlane) {
  ScenarioOptions o = scenario("chips", 5, 60.0);
  o.noise_xy_m = 0.0;
  o.capture_jitter_s = 0.0;
  const SimOutput s = run_scenario(o);
  const auto cams = cameras_of(s);
  constexpr double r = 0.0215;
  std::size_t flying = 0, rolling = 0, two_views_apart = 0;
  std::map<long, std::vector<Eigen::Vector2d>> views;
  for (const SimPacket& p : s.packets) {
    const long k = s.truth.ball_at(p.frame.t_capture_s, 1e-6);
    ASSERT_GE(k, 0);
    const Eigen::Vector3d ball = s.truth.balls[static_cast<std::size_t>(k)].p_m;
    const Eigen::Vector3d c = cams.at(p.frame.camera_id).centre_F_m();
    for (const BallDetection& d : p.frame.balls) {
      const Eigen::Vector3d on_plane = c + (ball - c) * (c.z() - r) / (c.z() - ball.z());
      EXPECT_LT((d.p_F_m - on_plane.head<2>()).norm(), 1e-9) << "camera " << p.frame.camera_id;
      if (ball.z() > r + 0.05) {
        ++flying;
        views[k].push_back(d.p_F_m);
        // Further from the camera than the ball: its shadow on the plane.
        EXPECT_GT((d.p_F_m - c.head<2>()).norm(), (ball.head<2>() - c.head<2>()).norm());
      } else if (ball.z() == r) {
        ++rolling;
        EXPECT_LT((d.p_F_m - ball.head<2>()).norm(), 1e-9);
      }
    }
  }
  for (const auto& [k, seen] : views)
    if (seen.size() >= 2 && (seen[0] - seen[1]).norm() > 0.05) ++two_views_apart;
  EXPECT_GT(flying, 500u);
  EXPECT_GT(rolling, 500u);
  EXPECT_GT(two_views_apart, 20u) << "cameras that both see a flying ball see it at different places";
}

// The truth of a chip: z rises and falls under gravity between bounces, and
// each bounce turns the vertical speed up.
TEST(SslScenario, ChipsFlyUnderGravityAndBounce) {
  const SimOutput s = run_scenario(scenario("chips", 6, 60.0));
  constexpr double r = 0.0215;
  std::size_t free_flight = 0, bounces = 0;
  double highest = 0.0;
  for (std::size_t i = 1; i < s.truth.balls.size(); ++i) {
    const BallTruth& a = s.truth.balls[i - 1];
    const BallTruth& b = s.truth.balls[i];
    highest = std::max(highest, b.p_m.z() - r);
    if (a.p_m.z() <= r || b.p_m.z() <= r) continue;
    // From the frame numbers: t_s is Unix time, whose doubles resolve only
    // 0.2 us, too coarse to difference at 60 Hz for this test.
    const double dt = (b.frame_number - a.frame_number) / 60.0;
    if (b.v_m_s.z() > a.v_m_s.z()) {
      ++bounces;  // only a floor contact can speed a ball up vertically
      continue;
    }
    // No contact between the rows: a parabola.
    EXPECT_NEAR((b.v_m_s.z() - a.v_m_s.z()) / dt, -9.81, 1e-4);
    EXPECT_NEAR(b.p_m.z(), a.p_m.z() + a.v_m_s.z() * dt - 0.5 * 9.81 * dt * dt, 1e-6);
    ++free_flight;
  }
  EXPECT_GT(free_flight, 400u);
  EXPECT_GT(bounces, 20u);
  EXPECT_GT(highest, 0.3);
  EXPECT_LT(highest, 1.3);  // 5 m/s at most, 57 degrees at most: (5 sin 1)^2 / 2g = 0.9 m
}

TEST(SslScenario, BallDetectionsVanishAtTheRequestedRate) {
  ScenarioOptions with_loss = scenario("lossy", 4, 30.0);
  ScenarioOptions without = with_loss;
  without.ball_vanish_p = 0.0;
  without.robot_vanish_p = 0.0;
  auto balls = [](const SimOutput& s) {
    std::size_t n = 0;
    for (const SimPacket& p : s.packets) n += p.frame.balls.size();
    return n;
  };
  // The same world but for the loss (which draws from a generator of its
  // own); over 30 s the ratio of detections is the survival rate.
  const double kept = static_cast<double>(balls(run_scenario(with_loss))) / balls(run_scenario(without));
  EXPECT_NEAR(kept, 1.0 - with_loss.ball_vanish_p, 0.02);
}

TEST(SslScenario, CameraClocksAreOffByAFixedAmountEach) {
  ScenarioOptions synced = scenario("passes", 6, 5.0);
  ScenarioOptions offset = synced;
  offset.camera_clock_offset_s = 0.004;
  const SimOutput a = run_scenario(synced), b = run_scenario(offset);
  ASSERT_EQ(a.packets.size(), b.packets.size());
  // The same world and arrivals; only each camera's stamps move, by one
  // constant per camera within the bound, and not all by the same.
  std::map<int, double> shift;
  for (std::size_t i = 0; i < a.packets.size(); ++i) {
    const CameraFrame& fa = a.packets[i].frame;
    const CameraFrame& fb = b.packets[i].frame;
    ASSERT_EQ(fa.camera_id, fb.camera_id);
    ASSERT_EQ(a.packets[i].receive_time_ns, b.packets[i].receive_time_ns);
    ASSERT_EQ(fa.balls.size(), fb.balls.size());
    const double d = fb.t_capture_s - fa.t_capture_s;
    if (!shift.count(fa.camera_id)) shift[fa.camera_id] = d;
    EXPECT_NEAR(d, shift[fa.camera_id], 1e-6) << "camera " << fa.camera_id;
    EXPECT_LE(std::abs(d), 0.004 + 1e-6);
  }
  ASSERT_GE(shift.size(), 2u);
  double lo = 1, hi = -1;
  for (const auto& [cam, d] : shift) lo = std::min(lo, d), hi = std::max(hi, d);
  EXPECT_GT(hi - lo, 1e-4);
}

TEST(SslScenario, UnknownScenarioNamesAreRejectedWithTheKnownOnes) {
  try {
    scenario("penalty-shootout", 1, 1.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("match"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vigil::sim
