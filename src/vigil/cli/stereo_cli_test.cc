// The juggling sensor end to end through the CLI on real image files:
// `vigil sim juggle` renders a scenario (PGM sequences, rig, truth),
// `vigil stereo` tracks it, `vigil stereo-eval` scores it against the truth.
#include "vigil/testing/child_process.h"
#include "vigil/testing/shared_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>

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

TEST(StereoCli, BallsLeavingTheViewAreFoundInTheFirstFieldBack) {
  // The paper's figure 3: every flight leaves both cameras' view at the top.
  const Scored s = render_track_score("high", "high", 5.0);
  ASSERT_TRUE(s.eval.is_object());
  const auto& re = s.eval["reentries"];
  ASSERT_GE(re.size(), 4u) << s.eval.dump();
  // A ball that comes back at the image's edge may be cut by it in the first
  // field (truncated, not measured); it must be measured in the next.
  int first_field = 0;
  for (const auto& e : re) {
    first_field += e["fields_to_measure"] == 0;
    EXPECT_GE(e["fields_to_measure"].get<int>(), 0) << e.dump();
    EXPECT_LE(e["fields_to_measure"].get<int>(), 1) << e.dump();
    ASSERT_FALSE(e["prediction_error_m"].is_null()) << e.dump();
    EXPECT_LT(e["prediction_error_m"].get<double>(), 0.04) << e.dump();
  }
  EXPECT_GE(4 * first_field, 3 * static_cast<int>(re.size())) << s.eval.dump();
  // Balls that come back cut by the image border are measured from their
  // visible part (attention/ballness.h, edge_cut_ball), and the run says so.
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

TEST(StereoCli, BadArgumentsAreExplained) {
  const fs::path dir = testing::temp_dir("stereo_cli_args");
  std::ofstream(dir / "rig.yaml") << "%YAML:1.0\ncameras: []\n";
  testing::Child c({testing::vigil_binary(), "stereo", "--rig", (dir / "rig.yaml").string(), "--cam",
                    "left=/nonexistent", "--out", (dir / "t.csv").string()});
  EXPECT_NE(c.wait_exit(milliseconds(20000)), 0);
  EXPECT_NE(c.output().find("vigil stereo:"), std::string::npos) << c.output();
}

}  // namespace
}  // namespace vigil
