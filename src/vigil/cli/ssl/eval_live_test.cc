// `vigil eval --live` end to end: a capture played in real time over
// loopback into a real `vigil serve` process, what it publishes scored at
// each frame's timestamp. The checks are the live path's promises:
// timestamps strictly increase, the published time is within a few ms of
// the oracle clock even when vision's clock drifts, serve is as accurate as
// the same tracker on a perfect clock, and every kick shows. These run in
// real time, after the other tests (scripts/test).
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

namespace vigil {
namespace {

using std::chrono::milliseconds;

nlohmann::json eval_live(std::vector<std::string> args, const std::string& name) {
  const std::string json = testing::temp_file("eval_live", name + ".json");
  args.insert(args.begin(), {testing::vigil_binary(), "eval", "--live"});
  args.insert(args.end(), {"--json", json});
  testing::Child child(args);
  const auto rc = child.wait_exit(milliseconds(120000));
  EXPECT_EQ(rc, 0) << child.output();
  std::ifstream in(json);
  if (!in) return {};
  return nlohmann::json::parse(in);
}

void expect_live_promises(const nlohmann::json& j, double seconds) {
  ASSERT_TRUE(j.is_object());
  EXPECT_GT(j["frames_received"].get<double>(), 0.9 * 100 * seconds) << "serve --rate 100";
  EXPECT_GT(j["frames_scored"].get<double>(), 0.9 * j["frames_received"].get<double>()) << j.dump(2);
  EXPECT_GT(j["live_ball_kicks_seen_mm"]["n"].get<double>(), 0.8 * j["frames_scored"].get<double>()) << j.dump(2);
  EXPECT_GT(j["kicks"].get<int>(), 0) << "the capture must hold kicks for the kick checks to mean anything";
  EXPECT_EQ(j["timestamps_not_increasing"], 0) << j.dump(2);
  EXPECT_LT(j["clock_error_ms"]["p95"].get<double>(), 5.0) << j.dump(2);
  EXPECT_LT(j["clock_error_ms"]["median"].get<double>(), 1.5) << j.dump(2);
  // As good as the same tracker given the same packets at the same moments
  // on the oracle's clock.
  EXPECT_LE(j["live_ball_kicks_seen_mm"]["rmse"].get<double>(),
            1.2 * j["perfect_clock_ball_kicks_seen_mm"]["rmse"].get<double>() + 0.5)
      << j.dump(2);
  EXPECT_EQ(j["kicks_never_shown"], 0) << j.dump(2);
  EXPECT_LE(j["kick_lag_frames"]["median"].get<double>(), 1.0) << j.dump(2);
}

TEST(EvalLive, ServeFollowsASimulatedMatchOnItsOwnClock) {
  const nlohmann::json j =
      eval_live({"--scenario", "passes", "--seed", "3", "--duration", "8", "--work",
                 testing::temp_dir("eval_live_sim").string()},
                "sim");
  expect_live_promises(j, 8.0);
  EXPECT_GT(j["kicks"].get<int>(), 0);
  EXPECT_NEAR(j["oracle_drift"].get<double>(), 0.0, 0.002) << "vigil's simulator does not drift";
}

TEST(EvalLive, AVisionClockFourPercentSlowWithJitterIsFollowed) {
  const nlohmann::json j =
      eval_live({"--scenario", "passes", "--seed", "4", "--duration", "8", "--work",
                 testing::temp_dir("eval_live_drift").string(), "--drift", "0.04", "--jitter-ms", "3"},
                "drift");
  expect_live_promises(j, 8.0);
  EXPECT_NEAR(j["oracle_drift"].get<double>(), 0.04, 0.01);
}

TEST(EvalLive, ServeFollowsAGrSimCaptureWhoseClockRunsSlow) {
  VIGIL_REQUIRE_SHARED(capture, "grsim/passes_204.log");
  std::string prefix = capture.string();
  prefix.resize(prefix.size() - 4);
  const nlohmann::json j = eval_live({"--capture", prefix, "--duration", "10"}, "grsim");
  expect_live_promises(j, 10.0);
  EXPECT_NEAR(j["oracle_drift"].get<double>(), 0.02, 0.005) << "grSim's clock runs about 2 % slow";
}

}  // namespace
}  // namespace vigil
