// `vigil eval --scenario`: simulate, track and score in one command; the
// scores must be those of `vigil sim` followed by `vigil eval --capture`.
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>

namespace vigil {
namespace {

using std::chrono::milliseconds;

std::string read_all(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(EvalCli, ScoresAScenarioInOneCommandAsSimThenEvalDoes) {
  const auto dir = testing::temp_dir("eval_cli");
  testing::Child one({testing::vigil_binary(), "eval", "--scenario", "passes", "--seed", "3", "--duration", "5",
                      "--work", (dir / "one").string(), "--json", (dir / "one.json").string()});
  ASSERT_EQ(one.wait_exit(milliseconds(60000)), 0) << one.output();
  EXPECT_NE(one.output().find("primary ball within 100 mm"), std::string::npos) << one.output();
  testing::Child sim({testing::vigil_binary(), "sim", "passes", "--seed", "3", "--duration", "5", "--out",
                      (dir / "two.log").string(), "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(60000)), 0) << sim.output();
  testing::Child two({testing::vigil_binary(), "eval", "--capture", (dir / "two").string(), "--json",
                      (dir / "two.json").string()});
  ASSERT_EQ(two.wait_exit(milliseconds(60000)), 0) << two.output();
  const std::string a = read_all(dir / "one.json"), b = read_all(dir / "two.json");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
}

// The accuracy targets at 0 % loss, on the grSim capture of passes
// (3 mm noise), by the project's own eval command: ball RMSE at most 3 mm
// and median at most 2 mm (placements left out: the ball is moved by
// hand), robots at most 3 mm. Measured 2.52 / 1.81 mm, robots 2.83 mm.
TEST(EvalCli, ThePassesCaptureMeetsTheAccuracyTargets) {
  VIGIL_REQUIRE_SHARED(log, "grsim/passes.log");
  const auto dir = testing::temp_dir("eval_targets");
  const std::string prefix = log.string().substr(0, log.string().size() - 4);
  testing::Child eval({testing::vigil_binary(), "eval", "--capture", prefix, "--json", (dir / "passes.json").string()});
  ASSERT_EQ(eval.wait_exit(milliseconds(60000)), 0) << eval.output();
  const nlohmann::json j = nlohmann::json::parse(read_all(dir / "passes.json"));
  const auto& ball = j.at("ball_position_without_placements_m");
  EXPECT_LE(ball.at("rmse").get<double>(), 0.003);
  EXPECT_LE(ball.at("median").get<double>(), 0.002);
  EXPECT_LE(j.at("robot_position_m").at("rmse").get<double>(), 0.003);
  EXPECT_GE(j.at("primary_within_100mm_share").get<double>(), 0.99);
  EXPECT_EQ(j.at("takeovers").get<int>(), j.at("placements").get<int>()) << "only placements may move the ball far";
}

// The 3 mm RMSE target does not hold on chips_proj (chips seen at their
// ground projections, as SSL-Vision reports them), and cannot:
// `vigil experiment chip-floor` puts an oracle that knows when and where
// each flight began in place of the tracker in flight. Knowing the launch
// angles' spread (41 +- 8 deg) the capture's RMSE is 17.22 mm (vigil
// 18.33); knowing every kick's own angle to a degree it is still 7.01 mm.
struct FloorFigures {
  double tracker_mm = NAN, floor_mm = NAN;
  std::string output;
};
// The last line: "capture (N instants): tracker RMSE X mm; with the floor
// in place of the tracker where it is determined Y mm". NaN when missing.
double number_after(const std::string& text, std::size_t from, const std::string& label) {
  const auto at = text.find(label, from);
  if (at == std::string::npos) return NAN;
  double x = NAN;
  return std::sscanf(text.c_str() + at + label.size(), " %lf", &x) == 1 ? x : NAN;
}
FloorFigures chip_floor_on(const std::string& prefix, const std::vector<std::string>& extra,
                           const std::filesystem::path& csv) {
  std::vector<std::string> args{testing::vigil_binary(), "experiment", "chip-floor", "--capture", prefix, "--csv",
                                csv.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  testing::Child c(args);
  FloorFigures f;
  EXPECT_EQ(c.wait_exit(milliseconds(60000)), 0) << c.output();
  f.output = c.output();
  const auto line = f.output.find("capture (");
  if (line == std::string::npos) return f;
  f.tracker_mm = number_after(f.output, line, "tracker RMSE");
  f.floor_mm = number_after(f.output, line, "where it is determined");
  return f;
}

TEST(ChipFloorCli, OnChipsProjEvenTheOracleFloorIsAboveTheThreeMillimetreTarget) {
  VIGIL_REQUIRE_SHARED(log, "grsim/chips_proj.log");
  const auto dir = testing::temp_dir("chip_floor_cli");
  const std::string prefix = log.string().substr(0, log.string().size() - 4);
  const FloorFigures spread = chip_floor_on(prefix, {}, dir / "floor.csv");
  ASSERT_FALSE(std::isnan(spread.floor_mm) || std::isnan(spread.tracker_mm)) << spread.output;
  EXPECT_GT(spread.floor_mm, 10.0) << spread.output;
  EXPECT_LT(spread.floor_mm, spread.tracker_mm) << spread.output;
  EXPECT_LT(spread.tracker_mm, 25.0) << spread.output;
  const std::string csv = read_all(dir / "floor.csv");
  EXPECT_EQ(csv.rfind("t_s,flight,frames_since_launch,sightings,determined,floor_error_m,tracker_error_m\n", 0), 0u);
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 500);
  const FloorFigures each = chip_floor_on(prefix, {"--elevation-per-flight"}, dir / "each.csv");
  ASSERT_FALSE(std::isnan(each.floor_mm)) << each.output;
  EXPECT_NE(each.output.find("each flight's own true angle +- 1.0 deg"), std::string::npos) << each.output;
  EXPECT_GT(each.floor_mm, 3.0) << each.output;
  EXPECT_LT(each.floor_mm, spread.floor_mm) << each.output;
  // The 2 mm median is out of reach too: half the capture's instants are in
  // flight (measured: 3.18 mm with the spread's prior, 2.63 mm knowing every
  // angle; vigil 3.98).
  for (const FloorFigures* f : {&spread, &each}) {
    const auto medians = f->output.find("capture medians:");
    ASSERT_NE(medians, std::string::npos) << f->output;
    const double tracker = number_after(f->output, medians, "tracker");
    const double floor = number_after(f->output, medians, "with the floor in place");
    EXPECT_GT(floor, 2.0) << f->output;
    EXPECT_LT(floor, tracker) << f->output;
  }
}

// The 3 mm RMSE target does not hold on vanish_b05 (each ball detection
// dropped with p = 0.5 per camera), and cannot by any tracker without a
// prior on the kicks' velocities: the lost-frame experiment's noisy floor,
// which knows every kick's instant and point and the truth's motion after
// it but must learn the kick's velocity from the (3 mm noisy) sightings,
// is at 3.60 mm over the capture (vigil 5.36 mm), the noise-free floor at
// 2.79 mm.
TEST(EvalCli, OnVanishB05EvenTheNoisyFloorIsAboveTheThreeMillimetreTarget) {
  VIGIL_REQUIRE_SHARED(log, "grsim/vanish_b05.log");
  const auto dir = testing::temp_dir("lost_frames_floor_cli");
  const std::string prefix = log.string().substr(0, log.string().size() - 4);
  testing::Child c({testing::vigil_binary(), "experiment", "lost-frames", "--capture", prefix, "--runs", "1",
                    "--shares", "0", "--quiet", "--json", (dir / "lf.json").string()});
  ASSERT_EQ(c.wait_exit(milliseconds(60000)), 0) << c.output();
  EXPECT_NE(c.output().find("floor_noisy"), std::string::npos) << c.output();  // the legend names it
  const nlohmann::json j = nlohmann::json::parse(read_all(dir / "lf.json"));
  const auto& share = j.at("shares").at(0);
  const double vigil = share.at("vigil").at("rmse_all_m").get<double>();
  const double floor = share.at("floor").at("rmse_all_m").get<double>();
  const double noisy = share.at("floor_noisy").at("rmse_all_m").get<double>();
  EXPECT_GT(noisy, 0.003);
  EXPECT_GT(noisy, floor);
  EXPECT_LT(noisy, vigil);
  EXPECT_GT(vigil, 0.003);
}

// vanish_b05 (grSim drops the ball from each camera half the time: 39 % of
// its frames have no ball) meets the 2 mm median target: the rolling
// ball's filter is tight (0.05 m/s^2), and a sighting
// just outside its gate is a manoeuvre, not a kick, while the ball rolls.
// Without that gate the tight filter declares kicks on noise: 19 against
// the capture's 16 (12 passes, 4 passes at robots), and restarts the
// velocity from a guess each time.
int kicks_declared(const std::string& output) {
  const auto at = output.find(" kicks,");
  if (at == std::string::npos) return -1;
  auto from = output.rfind(' ', at - 1);
  return std::atoi(output.c_str() + from + 1);
}
TEST(EvalCli, OnVanishB05TheMedianMeetsTheTwoMillimetreTargetAndNoiseIsNoKick) {
  VIGIL_REQUIRE_SHARED(log, "grsim/vanish_b05.log");
  const auto dir = testing::temp_dir("eval_vanish_median");
  const std::string prefix = log.string().substr(0, log.string().size() - 4);
  testing::Child eval({testing::vigil_binary(), "eval", "--capture", prefix, "--json", (dir / "vb.json").string()});
  ASSERT_EQ(eval.wait_exit(milliseconds(60000)), 0) << eval.output();
  const nlohmann::json j = nlohmann::json::parse(read_all(dir / "vb.json"));
  EXPECT_LE(j.at("ball_position_without_placements_m").at("median").get<double>(), 0.002);
  const int kicks = kicks_declared(eval.output());
  EXPECT_GT(kicks, 0) << eval.output();
  EXPECT_LE(kicks, 16) << eval.output();

  std::ofstream(dir / "off.yaml") << "balls:\n  manoeuvre_gate: false\n";
  testing::Child off({testing::vigil_binary(), "eval", "--capture", prefix, "--config", (dir / "off.yaml").string()});
  ASSERT_EQ(off.wait_exit(milliseconds(60000)), 0) << off.output();
  EXPECT_GT(kicks_declared(off.output()), 16) << off.output();
}

// `vigil eval` of a 60 s simulated scenario, as JSON.
nlohmann::json eval_scenario(const std::string& scenario, int seed, const std::string& yaml = "") {
  const std::string name = scenario + "_" + std::to_string(seed) + (yaml.empty() ? "" : "_cfg");
  const auto dir = testing::temp_dir("eval_" + name);
  std::vector<std::string> args{testing::vigil_binary(), "eval", "--scenario", scenario, "--seed",
                                std::to_string(seed), "--duration", "60", "--work", (dir / "work").string(),
                                "--json", (dir / "eval.json").string()};
  if (!yaml.empty()) {
    std::ofstream(dir / "options.yaml") << yaml;
    args.insert(args.end(), {"--config", (dir / "options.yaml").string()});
  }
  testing::Child c(args);
  const std::optional<int> exit_code = c.wait_exit(milliseconds(60000));
  EXPECT_EQ(exit_code, 0) << c.output();
  if (exit_code != 0) return nlohmann::json();  // the figures below are then NaN: every check fails
  return nlohmann::json::parse(read_all(dir / "eval.json"));
}
double rmse_without_placements(const nlohmann::json& j) {
  return j.is_object() ? j.at("ball_position_without_placements_m").at("rmse").get<double>() : NAN;
}
double longest_reacquisition_s(const nlohmann::json& j) {
  return j.is_object() ? j.at("reacquisition").at("all_s").at("max").get<double>() : NAN;
}
int placements(const nlohmann::json& j) { return j.is_object() ? j.at("placements").get<int>() : -1; }

// A ball put down by hand (the simulator's referee places a ball that left
// the field) among bursts of false balls: the primary must move to it
// within a tenth of a second, the time the evaluation leaves out after a
// placement. Before the hand-over asked every rival (not only the
// best-scored one), preferred one first seen after the ball vanished, took
// a hand-over to a false ball back when that vanished, and counted a
// candidate moved there by a "kick" as appearing anew, seeds 1-4
// re-acquired in 0.15 / 0.23 / 0.78 / 0.40 s and scored 119 / 346 / 787 /
// 219 mm; now 2.7-4.4 mm.
TEST(EvalCli, ABallPutDownIsTakenUpWithinATenthOfASecondAmongFalseBalls) {
  for (int seed : {1, 2, 3, 4}) {
    const nlohmann::json j = eval_scenario("false-balls", seed);
    ASSERT_GT(placements(j), 1) << seed;
    EXPECT_LT(rmse_without_placements(j), 0.010) << seed;
    EXPECT_LE(longest_reacquisition_s(j), 0.1) << seed;
  }
}

// Without the provisional hand-over (a hand-over to a false ball taken back
// when it vanishes), false-balls seed 1 follows a false ball for 0.15 s
// (133 mm against 4.4).
TEST(EvalCli, WithoutTheProvisionalHandOverAFalseBallKeepsTheBall) {
  const double by_default = rmse_without_placements(eval_scenario("false-balls", 1));
  const nlohmann::json off = eval_scenario("false-balls", 1, "balls:\n  provisional_handover_s: 0\n");
  EXPECT_LT(by_default, 0.010);
  EXPECT_GT(rmse_without_placements(off), 10 * by_default);
  EXPECT_GT(longest_reacquisition_s(off), 0.1);
}

// The simulated match, seed 5: at 31.47 s the ball at the field's edge is
// missed for three frames while a false ball, first seen 37 ms before the
// ball's last sighting, has been seen five times. With 50 ms of overlap it
// counted as appearing after the ball vanished and took over for 0.1 s
// (246 mm RMSE); with the default 20 ms it is no fresh rival (8.5 mm).
TEST(EvalCli, AFalseBallSeenWhileTheBallWasIsNoFreshRival) {
  const double by_default = rmse_without_placements(eval_scenario("match", 5));
  const double wide = rmse_without_placements(eval_scenario("match", 5, "balls:\n  handover_overlap_s: 0.05\n"));
  EXPECT_LT(by_default, 0.02);
  EXPECT_GT(wide, 10 * by_default);
}

// A ball that rolled off the field, beyond every camera's view, cannot miss
// frames, and the rule "the primary missed three expected frames" never
// fired: the ball put back on the field waited until it outscored the one
// that left (the simulated match, seed 7: 0.104 s, 65.16 mm RMSE). Now it
// is handed over as if the primary had missed them: 0.047 s, 3.91 mm.
TEST(EvalCli, ABallGoneOutOfViewIsHandedOverWhenPutBack) {
  const nlohmann::json j = eval_scenario("match", 7);
  ASSERT_GE(placements(j), 4);
  EXPECT_LE(longest_reacquisition_s(j), 0.07);
  EXPECT_LT(rmse_without_placements(j), 0.010);
}

// false-balls seed 11 at 55.83 s: the ball, rolling mid-field, is hidden
// for 0.67 s (and kicked meanwhile) while false balls come and go. One
// first seen 0.37 s after it vanished, 6.7 m away, took over: the ball
// could not have rolled there (8 m/s at most). A rival beyond that reach
// is no heir of a ball that vanished in play for 1 s
// (balls.unreachable_handover_s): 478 -> 206 mm without placements, the
// rest of the scenario's 12 seeds unchanged.
TEST(EvalCli, AFalseBallBeyondReachDoesNotTakeOverABallHiddenInPlay) {
  const double by_default = rmse_without_placements(eval_scenario("false-balls", 11));
  const double off = rmse_without_placements(eval_scenario("false-balls", 11, "balls:\n  unreachable_handover_s: 0\n"));
  EXPECT_LT(by_default, 0.25);
  EXPECT_GT(off, 0.4);
}

TEST(EvalCli, UnknownScenarioIsNamed) {
  testing::Child c({testing::vigil_binary(), "eval", "--scenario", "no-such-thing"});
  EXPECT_EQ(c.wait_exit(milliseconds(20000)), 2) << "misused";
  EXPECT_NE(c.output().find("no-such-thing"), std::string::npos) << c.output();
}

}  // namespace
}  // namespace vigil
