// A dataset is only worth scoring against when it can be produced again bit
// for bit, and when its files say what the format promises. Both are checked
// through the CLI, as a user would make one.
#include "vigil/stereo/sim/juggle_dataset.h"

#include "vigil/stereo/sim/juggle_rig.h"
#include "vigil/stereo/sources/rig_file.h"
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

namespace vigil::sim {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::vector<std::string> lines(const fs::path& p) {
  std::vector<std::string> out;
  std::istringstream in(slurp(p));
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Every file under dir, relative path -> bytes.
std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return out;
}

int run(const std::vector<std::string>& args, std::string* output = nullptr) {
  std::vector<std::string> argv = {vigil::testing::vigil_binary()};
  argv.insert(argv.end(), args.begin(), args.end());
  vigil::testing::Child child(argv);
  const int rc = child.wait_exit(std::chrono::milliseconds(120000)).value_or(-1);
  if (output) *output = child.output();
  return rc;
}

TEST(JuggleDataset, TheSameSeedGivesByteIdenticalFilesThroughTheCli) {
  const auto dir = vigil::testing::temp_dir("juggle_determinism");
  std::vector<std::map<std::string, std::string>> runs;
  for (const char* name : {"a", "b", "c"}) {
    const std::string seed = std::string(name) == "c" ? "4" : "3";
    std::string out;
    ASSERT_EQ(run({"sim", "juggle", "cross", "--out", (dir / name).string(), "--seed", seed, "--duration", "0.5",
                   "--width", "320", "--height", "256", "--quiet"},
                  &out),
              0)
        << out;
    runs.push_back(tree(dir / name));
  }
  ASSERT_GT(runs[0].size(), 60u);
  EXPECT_EQ(runs[0], runs[1]);
  EXPECT_NE(runs[0].at("left/000010.png"), runs[2].at("left/000010.png")) << "another seed, other noise";
  EXPECT_NE(runs[0].at("truth.csv"), runs[2].at("truth.csv")) << "and another world";
}

TEST(JuggleDataset, FilesHaveTheDocumentedLayout) {
  const auto dir = vigil::testing::temp_dir("juggle_layout") / "two";
  std::string out;
  ASSERT_EQ(run({"sim", "juggle", "two", "--out", dir.string(), "--duration", "1.5", "--fps", "20", "--width", "256",
                 "--height", "200", "--ext", ".pgm"},
                &out),
            0)
      << out;
  EXPECT_NE(out.find("sim juggle two"), std::string::npos) << out;
  const RigFileResult rig = read_rig_file(dir / "rig.yaml");
  ASSERT_TRUE(rig.ok()) << rig.error;
  ASSERT_EQ(rig.rig.size(), 2);
  EXPECT_EQ(rig.rig.camera(0).width_px, 256);
  const int fields = 30;  // 1.5 s at 20 Hz
  for (const char* cam : {"left", "right"}) {
    EXPECT_TRUE(fs::exists(dir / cam / "000000.pgm"));
    EXPECT_TRUE(fs::exists(dir / cam / "000029.pgm"));
    EXPECT_FALSE(fs::exists(dir / cam / "000030.pgm"));
    const auto times = lines(dir / cam / "times.csv");
    ASSERT_EQ(times.size(), fields + 1u);
    EXPECT_EQ(times[0], "frame,t_s");
  }
  const auto truth = lines(dir / "truth.csv");
  ASSERT_EQ(truth.size(), 1u + 2u * fields);
  EXPECT_EQ(truth[0], "t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,in_flight");
  EXPECT_EQ(truth[3].rfind("0.050000,0,", 0), 0u) << truth[3];
  const auto dense = lines(dir / "truth_1khz.csv");
  EXPECT_EQ(dense.size(), 1u + 2u * 1501u);
  const auto impacts = lines(dir / "impacts.csv");
  EXPECT_EQ(impacts[0], "t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,ball_id");
  EXPECT_GE(impacts.size(), 1u + 2u) << "a two-juggle bats about every 0.45 s";
  const auto pixels = lines(dir / "pixels.csv");
  EXPECT_EQ(pixels[0], "frame,t_s,camera,ball_id,u_px,v_px,radius_px,in_view,occluded,merged");
  EXPECT_EQ(pixels.size(), 1u + 2u * 2u * fields);
  EXPECT_FALSE(lines(dir / "events.csv").empty());
  EXPECT_NE(slurp(dir / "meta.yaml").find("scenario: two"), std::string::npos);
}

TEST(JuggleDataset, TheSslSimulatorStillRunsBesideIt) {
  const auto dir = vigil::testing::temp_dir("juggle_ssl");
  std::string out;
  ASSERT_EQ(run({"sim", "passes", "--duration", "0.5", "--out", (dir / "p.log").string(), "--quiet"}, &out), 0) << out;
  EXPECT_TRUE(fs::exists(dir / "p.sim_ball.csv"));
  EXPECT_NE(run({"sim", "--duration", "0.5", "--quiet"}, &out), 0) << "no scenario: refused";
  EXPECT_NE(run({"sim", "juggle", "nine", "--out", (dir / "x").string(), "--quiet"}, &out), 0);
  EXPECT_NE(out.find("unknown scenario 'nine'"), std::string::npos) << out;
}

TEST(JuggleDataset, TheMocapRecordingRendersThroughTheCli) {
  VIGIL_REQUIRE_SHARED(path, "real/juggling/6_throws_minimal_tracking_loss.tsv");
  const auto dir = vigil::testing::temp_dir("juggle_mocap") / "m";
  std::string out;
  ASSERT_EQ(run({"sim", "juggle", "mocap", "--input", path.string(), "--out", dir.string(), "--duration", "1.0",
                 "--width", "256", "--height", "200"},
                &out),
            0)
      << out;
  EXPECT_NE(out.find("6 throws"), std::string::npos) << out;
  EXPECT_NE(out.find("scaled by 1.01"), std::string::npos) << "levelled against gravity: " << out;
  bool centre = false;
  for (const auto& l : lines(dir / "meta.yaml")) centre = centre || l.find("mocap_truth: ball_centre") != std::string::npos;
  EXPECT_TRUE(centre) << "the truth is the ball's centre";
  const auto truth = lines(dir / "truth.csv");
  ASSERT_GT(truth.size(), 50u);
  EXPECT_EQ(truth[10].substr(truth[10].size() - 2), ",1") << "in flight at the start of the recording";
}

}  // namespace
}  // namespace vigil::sim
