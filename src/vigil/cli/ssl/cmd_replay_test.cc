// End to end through the CLI on real files: `vigil sim` writes a log,
// `vigil replay` tracks it, and the output log must hold every input record
// plus one TrackerWrapperPacket per detection packet, stamped with that
// packet's t_capture; `vigil eval` must score it.
#include "ssl_tracked.pb.h"
#include "ssl_vision_wrapper.pb.h"
#include "vigil/ssl/sources/log/log_reader.h"
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <set>

namespace vigil {
namespace {

using std::chrono::milliseconds;

TEST(ReplayCli, OneTrackedFramePerDetectionAtItsCaptureTime) {
  const auto dir = testing::temp_dir("replay_cli");
  const std::string in = (dir / "m.log").string(), out = (dir / "m.tracked.log").string();
  const std::string csv = (dir / "m.balls.csv").string();
  testing::Child sim({testing::vigil_binary(), "sim", "match", "--seed", "2", "--duration", "5", "--out", in, "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(20000)), 0) << sim.output();
  testing::Child replay({testing::vigil_binary(), "replay", in, "--out", out, "--csv", csv});
  ASSERT_EQ(replay.wait_exit(milliseconds(20000)), 0) << replay.output();
  // The match scenario repeats about 1 % of its packets from a second sender.
  std::smatch dup;
  ASSERT_TRUE(std::regex_search(replay.output(), dup, std::regex("([0-9]+) duplicate frames"))) << replay.output();
  EXPECT_GT(std::stoi(dup[1]), 0) << replay.output();

  log::LogReader reader(out);
  log::LogRecord r;
  std::vector<double> detection_times, tracked_times;
  std::set<std::string> uuids;
  std::size_t tracked_with_ball = 0;
  SSL_WrapperPacket w;
  vigil::tracked::TrackerWrapperPacket t;
  while (reader.next(r)) {
    if (r.type == 4 && w.ParseFromString(r.payload) && w.has_detection()) detection_times.push_back(w.detection().t_capture());
    if (r.type == 5) {
      ASSERT_TRUE(t.ParseFromString(r.payload));
      tracked_times.push_back(t.tracked_frame().timestamp());
      uuids.insert(t.uuid());
      tracked_with_ball += t.tracked_frame().balls_size() > 0;
      EXPECT_EQ(t.tracked_frame().robots_size() > 0, true);
      // vigil follows chips in 3D, and says so.
      const auto& caps = t.tracked_frame().capabilities();
      EXPECT_NE(std::find(caps.begin(), caps.end(), vigil::tracked::CAPABILITY_DETECT_FLYING_BALLS), caps.end());
    }
  }
  EXPECT_FALSE(reader.problem().has_value());
  ASSERT_GT(detection_times.size(), 1000u);
  ASSERT_EQ(tracked_times.size(), detection_times.size());
  for (std::size_t i = 0; i < tracked_times.size(); ++i) ASSERT_EQ(tracked_times[i], detection_times[i]) << i;
  EXPECT_EQ(uuids.size(), 1u);
  EXPECT_GT(tracked_with_ball, tracked_times.size() * 9 / 10);

  std::ifstream c(csv);
  std::string line;
  std::size_t rows = 0;
  std::getline(c, line);
  EXPECT_EQ(line.rfind("output,t_s,camera_id,frame_number,ball_present", 0), 0u) << line;
  while (std::getline(c, line)) ++rows;
  EXPECT_EQ(rows, tracked_times.size());

  testing::Child eval({testing::vigil_binary(), "eval", "--capture", (dir / "m").string(), "--json",
                       (dir / "m.json").string()});
  ASSERT_EQ(eval.wait_exit(milliseconds(20000)), 0) << eval.output();
  EXPECT_NE(eval.output().find("primary ball within 100 mm"), std::string::npos) << eval.output();
}

TEST(ReplayCli, ATruncatedLogIsReplayedUpToTheDamageAndSaysWhere) {
  const auto dir = testing::temp_dir("replay_cut");
  const std::string in = (dir / "p.log").string(), cut = (dir / "cut.log").string();
  testing::Child sim({testing::vigil_binary(), "sim", "passes", "--duration", "2", "--out", in, "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(20000)), 0);
  std::filesystem::copy_file(in, cut);
  std::filesystem::resize_file(cut, std::filesystem::file_size(in) - 7);
  testing::Child replay({testing::vigil_binary(), "replay", cut, "--out", (dir / "o.log").string()});
  EXPECT_EQ(replay.wait_exit(milliseconds(20000)), 1) << replay.output();
  EXPECT_NE(replay.output().find("everything before it was replayed"), std::string::npos) << replay.output();
}

// `vigil replay a.log --out a.log` once truncated the log it was about to
// read. Every output is checked against the input, by file, not by name.
TEST(ReplayCli, RefusesToWriteOverItsInput) {
  const auto dir = testing::temp_dir("replay_overwrite");
  const std::string in = (dir / "m.log").string();
  testing::Child sim({testing::vigil_binary(), "sim", "passes", "--duration", "2", "--out", in, "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(20000)), 0) << sim.output();
  const auto size = std::filesystem::file_size(in);
  std::filesystem::create_symlink(in, dir / "link.log");
  for (const std::vector<std::string>& outputs :
       {std::vector<std::string>{"--out", in}, {"--out", (dir / "link.log").string()},
        {"--out", (dir / "ok.log").string(), "--csv", (dir / "." / "m.log").string()}}) {
    std::vector<std::string> argv{testing::vigil_binary(), "replay", in};
    argv.insert(argv.end(), outputs.begin(), outputs.end());
    testing::Child replay(argv);
    const auto rc = replay.wait_exit(milliseconds(20000));
    EXPECT_NE(rc, 0) << replay.output();
    EXPECT_NE(replay.output().find("it is the input"), std::string::npos) << replay.output();
    EXPECT_EQ(std::filesystem::file_size(in), size) << "the input is untouched";
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "ok.log")) << "nothing written when refused";
}

}  // namespace
}  // namespace vigil
