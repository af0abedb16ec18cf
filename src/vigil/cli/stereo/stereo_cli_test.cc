// The juggling sensor end to end through the CLI on real image files:
// `vigil sim juggle` renders a scenario (PGM sequences, rig, truth),
// `vigil stereo` tracks it, `vigil stereo-eval` scores it against the truth.
#include "vigil/stereo/sim/juggle_rig.h"
#include "vigil/stereo/sources/rig_file.h"
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace vigil {
namespace {

using std::chrono::milliseconds;
namespace fs = std::filesystem;

struct Scored {
  nlohmann::json eval;
  std::string stereo_output;
};

// Renders SCENARIO at a reduced size (the intrinsics scale with it), tracks
// it and returns the evaluation.
Scored render_track_score(const std::string& name, const std::string& scenario, double duration_s,
                          const std::vector<std::string>& extra_stereo_args = {},
                          const std::function<void(const fs::path&)>& damage = {}) {
  const fs::path dir = testing::temp_dir("stereo_cli_" + name);
  fs::remove_all(dir / "data");
  testing::Child sim({testing::vigil_binary(), "sim", "juggle", scenario, "--out", (dir / "data").string(),
                      "--duration", std::to_string(duration_s), "--width", "640", "--height", "512", "--ext",
                      ".pgm", "--quiet"});
  EXPECT_EQ(sim.wait_exit(milliseconds(120000)), 0) << sim.output();
  if (damage) damage(dir / "data");
  const fs::path d = dir / "data";
  std::vector<std::string> args = {testing::vigil_binary(), "stereo", "--rig", (d / "rig.yaml").string(),
                                   "--cam", "left=" + (d / "left").string(), "--cam",
                                   "right=" + (d / "right").string(), "--impacts", (d / "impacts.csv").string(),
                                   "--out", (dir / "tracks.csv").string(), "--points",
                                   (dir / "points.csv").string(), "--exposure", "0.004"};
  args.insert(args.end(), extra_stereo_args.begin(), extra_stereo_args.end());
  testing::Child stereo(args);
  Scored s;
  EXPECT_EQ(stereo.wait_exit(milliseconds(120000)), 0) << stereo.output();
  s.stereo_output = stereo.output();
  testing::Child eval({testing::vigil_binary(), "stereo-eval", "--rig", (d / "rig.yaml").string(), "--truth",
                       (d / "truth_1khz.csv").string(), "--tracks", (dir / "tracks.csv").string(), "--points",
                       (dir / "points.csv").string(), "--json"});
  EXPECT_EQ(eval.wait_exit(milliseconds(60000)), 0) << eval.output();
  s.eval = nlohmann::json::parse(eval.output(), nullptr, false);
  EXPECT_FALSE(s.eval.is_discarded()) << eval.output();
  return s;
}

TEST(StereoCli, TwoBallsCrossingInOneCameraKeepTheirIdentities) {
  // The paper's figures 4 and 5: the balls' images cross in the left camera
  // on every flight; its windows fail while they overlap and the right
  // camera keeps both tracks going.
  const Scored s = render_track_score("cross", "cross", 4.0);
  ASSERT_TRUE(s.eval.is_object());
  EXPECT_EQ(s.eval["identity_swaps"], 0) << s.eval.dump();
  EXPECT_EQ(s.eval["track_breaks"], 0) << s.eval.dump();
  EXPECT_LT(s.eval["lost_share_in_view"].get<double>(), 0.01) << s.eval.dump();
  // Half-size images: a pixel is twice as large as in the full-size rig.
  EXPECT_LT(s.eval["estimate_in_view"]["median_m"].get<double>(), 0.004) << s.eval.dump();
  EXPECT_GT(s.eval["raw_in_view"]["n"].get<int>(), 200) << s.eval.dump();
}

TEST(StereoCli, ThePaddlesRestitutionIsLearnedFromTheFlights) {
  // The renders' paddle has a restitution of 0.7; the tracker is told 0.85.
  // The flights after the impacts show the real law, and the learned law
  // averages the flights down through the impacts better than the wrong one.
  const Scored learned = render_track_score("learn", "two", 6.0, {"--restitution", "0.85"});
  const Scored told = render_track_score("learn_off", "two", 6.0, {"--restitution", "0.85", "--no-impact-learning"});
  ASSERT_TRUE(learned.eval.is_object() && told.eval.is_object());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(learned.stereo_output, m,
                                std::regex("impact law: restitution ([0-9.]+) \\+- ([0-9.]+), residual ([0-9.]+) "
                                           "m/s \\(learned from ([0-9]+)")))
      << learned.stereo_output;
  EXPECT_NEAR(std::stod(m[1].str()), 0.7, 0.01) << learned.stereo_output;
  EXPECT_LT(std::stod(m[3].str()), 0.1) << learned.stereo_output;
  EXPECT_GE(std::stoi(m[4].str()), 4) << learned.stereo_output;
  EXPECT_NE(told.stereo_output.find("impact law: restitution 0.85 +- 0.03, residual 0.15 m/s (configured; usable impacts so far 0"),
            std::string::npos)
      << told.stereo_output;
  const double with = learned.eval["estimate_in_view"]["rmse_m"].get<double>();
  const double without = told.eval["estimate_in_view"]["rmse_m"].get<double>();
  std::printf("estimate RMSE: learned law %.3f mm, told 0.85 %.3f mm\n", 1e3 * with, 1e3 * without);
  EXPECT_LT(with, 0.95 * without);
  EXPECT_EQ(learned.eval["identity_swaps"], 0) << learned.eval.dump();
  EXPECT_EQ(learned.eval["track_breaks"], 0) << learned.eval.dump();
}

TEST(StereoCli, TheQuietFlightModelAveragesADragFreeFlightDown) {
  // The renders' flights obey gravity exactly: the quiet flight model's
  // small unmodelled acceleration (default 0.003 m/s^2) lets a flight's
  // fields average the raw triangulation further down than 0.01 would
  // (measured here: estimate / raw 0.503 against 0.527; at full size and
  // 10 s, 0.461 against 0.495).
  const Scored now = render_track_score("quiet", "two", 4.0, {"--restitution", "0.7"});
  const Scored before = render_track_score("quiet_001", "two", 4.0, {"--restitution", "0.7", "--quiet-accel-noise", "0.01"});
  ASSERT_TRUE(now.eval.is_object() && before.eval.is_object());
  auto ratio = [](const nlohmann::json& e) {
    return e["estimate_in_view"]["rmse_m"].get<double>() / e["raw_in_view"]["rmse_m"].get<double>();
  };
  std::printf("estimate / raw: quiet model at 0.003 %.3f, at 0.01 %.3f\n", ratio(now.eval), ratio(before.eval));
  EXPECT_LT(ratio(now.eval), 0.97 * ratio(before.eval));
  EXPECT_LT(ratio(now.eval), 0.55);
  EXPECT_EQ(now.eval["identity_swaps"], 0) << now.eval.dump();
  EXPECT_EQ(now.eval["track_breaks"], 0) << now.eval.dump();
}

TEST(StereoCli, BallsLeavingTheViewAreFoundInTheFirstFieldBack) {
  // The paper's figure 3: every flight leaves both cameras' view at the top.
  const Scored s = render_track_score("high", "high", 5.0);
  ASSERT_TRUE(s.eval.is_object());
  const auto& re = s.eval["reentries"];
  ASSERT_GE(re.size(), 4u) << s.eval.dump();
  // Every ball is measured in the first field it is back in view (also when
  // the image border cuts it there), where the prediction through the flight
  // out of view was within 2 mm (measured here: at most 1.15 mm; the README's
  // figure, 1.1 mm, is for 10 s at full size).
  for (const auto& e : re) {
    std::printf("re-entry: %s\n", e.dump().c_str());
    EXPECT_EQ(e["fields_to_measure"].get<int>(), 0) << e.dump();
    ASSERT_FALSE(e["prediction_error_m"].is_null()) << e.dump();
    EXPECT_LT(e["prediction_error_m"].get<double>(), 0.002) << e.dump();
  }
  // Balls that come back cut by the image border are measured from their
  // visible part (stereo/attention/ballness.h, edge_cut_ball), and the run says so.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(s.stereo_output, m, std::regex("of them cut by the image border ([0-9]+)")))
      << s.stereo_output;
  EXPECT_GT(std::stoi(m[1].str()), 0) << s.stereo_output;
  EXPECT_EQ(s.eval["identity_swaps"], 0) << s.eval.dump();
  EXPECT_EQ(s.eval["track_breaks"], 0) << s.eval.dump();
}

TEST(StereoCli, DamagedFilesAreCountedAndTheRestIsTracked) {
  // A truncated image, a garbage line in times.csv and in the impacts file:
  // each is named and skipped, the run goes on with the good data.
  const Scored s = render_track_score("damaged", "two", 3.0, {}, [](const fs::path& d) {
    fs::resize_file(d / "left" / "000050.pgm", 100);
    std::ofstream(d / "impacts.csv", std::ios::app) << "not-a-time,1,2,3,4,5,6,0\n";
  });
  EXPECT_NE(s.stereo_output.find("1 unreadable"), std::string::npos) << s.stereo_output;
  EXPECT_NE(s.stereo_output.find("not a finite number"), std::string::npos) << s.stereo_output;
  ASSERT_TRUE(s.eval.is_object());
  EXPECT_EQ(s.eval["identity_swaps"], 0) << s.eval.dump();
  EXPECT_LT(s.eval["lost_share_in_view"].get<double>(), 0.02) << s.eval.dump();
}

// The oracle floor through the command: five balls caught and thrown,
// rendered, tracked and scored with the scenario's events. The floor is
// scored on the very fields of the raw triangulation's line, and adds lines
// after the table without changing it.
TEST(StereoCli, StereoEvalReportsTheOracleFloorOnARenderedJuggle) {
  const Scored s = render_track_score("floor", "five", 2.0);
  ASSERT_TRUE(s.eval.is_object());
  const fs::path dir = testing::temp_dir("stereo_cli_floor"), d = dir / "data";
  const std::vector<std::string> eval = {testing::vigil_binary(), "stereo-eval", "--rig", (d / "rig.yaml").string(),
                                         "--truth", (d / "truth_1khz.csv").string(), "--tracks",
                                         (dir / "tracks.csv").string(), "--points", (dir / "points.csv").string()};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = eval;
    args.insert(args.end(), extra.begin(), extra.end());
    testing::Child c(args);
    EXPECT_EQ(c.wait_exit(milliseconds(60000)), 0) << c.output();
    return c.output();
  };
  const nlohmann::json j =
      nlohmann::json::parse(with({"--events", (d / "events.csv").string(), "--json"}), nullptr, false);
  ASSERT_TRUE(j.is_object() && j.contains("oracle_floor")) << j.dump();
  const auto& f = j["oracle_floor"];
  EXPECT_EQ(f["all"]["raw"]["n"], s.eval["raw_in_view"]["n"]) << f.dump();
  EXPECT_NEAR(f["all"]["raw"]["rmse_m"].get<double>(), s.eval["raw_in_view"]["rmse_m"].get<double>(), 1e-12);
  EXPECT_EQ(f["in_flight"]["raw"]["n"].get<int>() + f["in_hand"]["raw"]["n"].get<int>(),
            f["all"]["raw"]["n"].get<int>());
  EXPECT_GT(f["in_hand"]["raw"]["n"].get<int>(), 20) << f.dump();
  EXPECT_EQ(f["inconsistent_events"], 0) << f.dump();
  EXPECT_EQ(f["histories"], 5) << f.dump();
  EXPECT_EQ(f["impacts"], 0) << f.dump();
  // Knowing the events averages the flights down; a hold's two extra
  // parameters average less.
  const double all = f["all"]["floor"]["rmse_m"].get<double>() / f["all"]["raw"]["rmse_m"].get<double>();
  const double flight = f["in_flight"]["floor"]["rmse_m"].get<double>() / f["in_flight"]["raw"]["rmse_m"].get<double>();
  const double hand = f["in_hand"]["floor"]["rmse_m"].get<double>() / f["in_hand"]["raw"]["rmse_m"].get<double>();
  EXPECT_LT(all, 0.9) << f.dump();
  EXPECT_LT(flight, hand) << f.dump();
  EXPECT_GT(flight, 0.2) << f.dump();
  // points.csv says how likely the observer holds each ball in a hand.
  {
    std::ifstream in(dir / "points.csv");
    std::string header, line;
    std::getline(in, header);
    ASSERT_EQ(header.substr(header.rfind(',') + 1), "held_p") << header;
    // Five's hands hold the balls near 0.85 m; flights rise to 1.8 m.
    int rows = 0, held = 0;
    double high_sum = 0.0, low_sum = 0.0;
    int high = 0, low = 0;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      ASSERT_EQ(cells.size(), 14u) << line;
      const double z = std::stod(cells[9]), p = std::stod(cells[13]);
      EXPECT_GE(p, 0.0) << line;
      EXPECT_LE(p, 1.0) << line;
      held += p > 0.5;
      ++rows;
      if (z > 1.2) high_sum += p, ++high;
      if (z < 0.95) low_sum += p, ++low;
    }
    EXPECT_GT(rows, 100);
    EXPECT_GT(held, 0) << "five's balls are caught and thrown";
    ASSERT_GT(high, 20);
    ASSERT_GT(low, 20);
    EXPECT_LT(high_sum / high, 0.05) << "a ball high above the hands flies";
    EXPECT_GT(low_sum / low, 3.0 * high_sum / high) << "low, near the hands, it may be held: " << low_sum / low;
  }
  // The table: the same lines as without --events, then the floor's.
  const std::string plain = with({}), floored = with({"--events", (d / "events.csv").string()});
  EXPECT_EQ(floored.rfind(plain, 0), 0u) << plain << "\n---\n" << floored;
  EXPECT_NE(floored.find("oracle floor: causal least squares knowing the events (one cubic per hold"),
            std::string::npos)
      << floored;
}

TEST(StereoCli, StereoEvalExplainsAMissingOrMalformedEventsFile) {
  const fs::path dir = testing::temp_dir("stereo_cli_events");
  ASSERT_EQ(write_rig_file(dir / "rig.yaml", sim::make_juggle_rig()), "");
  std::ofstream(dir / "truth.csv") << "t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,in_flight\n0,0,0,0,0.9,0,0,0,1\n";
  std::ofstream(dir / "tracks.csv") << "t_s,ball_id,x_m,y_m,z_m\n0,1,0,0,0.9\n";
  std::ofstream(dir / "points.csv") << "t_s,track_id,confirmed,cameras,pred_x_m,pred_y_m,pred_z_m,x_m,y_m,z_m,raw_x_m,"
                                       "raw_y_m,raw_z_m\n0,1,1,2,0,0,0.9,0,0,0.9,0,0,0.9\n";
  auto run = [&](const std::string& events, bool points = true) {
    std::vector<std::string> args = {testing::vigil_binary(), "stereo-eval", "--rig", (dir / "rig.yaml").string(),
                                     "--truth", (dir / "truth.csv").string(), "--tracks",
                                     (dir / "tracks.csv").string(), "--events", events};
    if (points) args.insert(args.end(), {"--points", (dir / "points.csv").string()});
    testing::Child c(args);
    const std::optional<int> rc = c.wait_exit(milliseconds(20000));
    EXPECT_TRUE(rc.has_value()) << c.output();  // exited, not killed for overstaying
    EXPECT_NE(rc, 0) << c.output();
    EXPECT_EQ(c.output().find("oracle floor"), std::string::npos) << c.output();
    return c.output();
  };
  auto file = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const char* kHeader = "t_s,ball_id,kind,hand,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s\n";
  EXPECT_NE(run((dir / "missing.csv").string()).find("--events"), std::string::npos);
  const std::string bad_kind =
      run(file("kind.csv", std::string(kHeader) + "0.1,0,throw,0,0,0,1,0,0,4\n0.5,0,juggle,0,0,0,1,0,0,4\n"));
  EXPECT_NE(bad_kind.find("kind.csv: line 3: kind 'juggle' is not throw, catch or impact"), std::string::npos)
      << bad_kind;
  const std::string bad_time = run(file("time.csv", std::string(kHeader) + "soon,0,throw,0,0,0,1,0,0,4\n"));
  EXPECT_NE(bad_time.find("time.csv: line 2: column 't_s' is not a finite number"), std::string::npos) << bad_time;
  const std::string bad_ball = run(file("ball.csv", std::string(kHeader) + "0.1,0.5,throw,0,0,0,1,0,0,4\n"));
  EXPECT_NE(bad_ball.find("column 'ball_id' is not an integer"), std::string::npos) << bad_ball;
  const std::string no_kind = run(file("header.csv", "t_s,ball_id\n0.1,0\n"));
  EXPECT_NE(no_kind.find("header.csv: line 1: no column 'kind'"), std::string::npos) << no_kind;
  EXPECT_NE(run(file("empty.csv", "")).find("empty file"), std::string::npos);
  // The floor is scored on the fields: without --points there are none.
  EXPECT_NE(run(file("good.csv", kHeader), false).find("--points"), std::string::npos);
}

TEST(StereoCli, BadArgumentsAreExplained) {
  const fs::path dir = testing::temp_dir("stereo_cli_args");
  std::ofstream(dir / "rig.yaml") << "%YAML:1.0\ncameras: []\n";
  testing::Child c({testing::vigil_binary(), "stereo", "--rig", (dir / "rig.yaml").string(), "--cam",
                    "left=/nonexistent", "--out", (dir / "t.csv").string()});
  EXPECT_NE(c.wait_exit(milliseconds(20000)), 0);
  EXPECT_NE(c.output().find("vigil stereo:"), std::string::npos) << c.output();
  for (const char* option : {"--mean-held", "--mean-flight", "--held-accel-noise"}) {
    testing::Child bad({testing::vigil_binary(), "stereo", "--rig", (dir / "rig.yaml").string(), "--cam",
                        "left=/nonexistent", "--out", (dir / "t.csv").string(), option, "0"});
    EXPECT_NE(bad.wait_exit(milliseconds(20000)), 0) << option;
    EXPECT_NE(bad.output().find(option), std::string::npos) << bad.output();
  }
}

}  // namespace
}  // namespace vigil
