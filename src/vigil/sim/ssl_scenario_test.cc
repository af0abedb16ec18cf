// The simulator is the test bench: it must be deterministic, and its noise
// and loss must be what was asked for, or every accuracy figure built on it
// means nothing.
#include "vigil/sim/ssl_scenario.h"

#include "vigil/testing/child_process.h"
#include "vigil/testing/shared_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>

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

TEST(SslScenario, DetectionNoiseHasTheRequestedDeviation) {
  ScenarioOptions o = scenario("passes", 3, 20.0);
  o.noise_xy_m = 0.004;
  o.capture_jitter_s = 0.0;  // detections and truth at the same instant
  const SimOutput s = run_scenario(o);
  double sum2 = 0;
  std::size_t n = 0;
  for (const SimPacket& p : s.packets) {
    const auto [lo, hi] = s.truth.robots_at(p.frame.t_capture_s, 1e-6);
    for (const RobotDetection& d : p.frame.robots) {
      for (std::size_t i = lo; i < hi; ++i) {
        const RobotTruth& t = s.truth.robots[i];
        if (t.team != d.team || t.id != d.id) continue;
        sum2 += (d.p_F_m - t.p_m).squaredNorm();
        n += 2;
      }
    }
  }
  ASSERT_GT(n, 10000u);
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(n)), 0.004, 0.0002);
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
  // The same settings but for the loss (the worlds differ in detail, as the
  // loss draws from the same generator); over 30 s the ratio of detections
  // is the survival rate.
  const double kept = static_cast<double>(balls(run_scenario(with_loss))) / balls(run_scenario(without));
  EXPECT_NEAR(kept, 1.0 - with_loss.ball_vanish_p, 0.05);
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
