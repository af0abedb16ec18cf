// What a new user sees when they mistype: the unknown word, the nearest
// command, and exit code 2 (misuse), from both binaries; and the one rule
// for exit codes: 0 done, 1 failed while running, 2 misused.
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <fstream>

namespace vigil {
namespace {

using std::chrono::milliseconds;

TEST(CliMessages, AnUnknownCommandIsNamedWithTheNearestOne) {
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::string vigil = testing::vigil_binary();
  const std::string stereo = vigil + "-stereo";
  for (const Case& c : {Case{{vigil, "frobnicate"}, "'frobnicate' is not a command; `vigil --help` lists them"},
                        Case{{vigil, "repaly", "x.log"}, "(did you mean 'replay'?)"},
                        Case{{vigil, "sevre"}, "(did you mean 'serve'?)"},
                        Case{{stereo, "stereoo"}, "(did you mean 'stereo'?)"}}) {
    testing::Child child(c.args);
    EXPECT_EQ(child.wait_exit(milliseconds(10000)), 2) << child.output();
    EXPECT_NE(child.output().find(c.says), std::string::npos) << child.output();
  }
}

TEST(CliMessages, ExitCodesAreZeroDoneOneFailedTwoMisused) {
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string says;
  };
  const std::string vigil = testing::vigil_binary();
  const std::string stereo = vigil + "-stereo";
  const auto dir = testing::temp_dir("exit_codes");
  const std::string text = (dir / "notalog.txt").string(), out = (dir / "out.log").string();
  std::ofstream(text) << "hi\n";
  const std::vector<Case> cases = {
      {{vigil, "--help"}, 0, "Subcommands:"},
      {{vigil, "--version"}, 0, "vigil 0.1.0"},
      {{vigil, "replay"}, 2, "input is required"},
      {{vigil, "replay", (dir / "missing.log").string(), "--out", out}, 2, "File does not exist"},
      {{vigil, "serve", "--rate", "0"}, 2, "not in range"},
      {{vigil, "replay", text, "--out", out, "--bogus"}, 2, "--bogus"},
      {{vigil, "eval", "--live"}, 2, "give --capture DIR/NAME or --scenario NAME"},
      {{vigil, "eval", "--scenario", "nosuchscenario"}, 2, "unknown scenario 'nosuchscenario'"},
      {{vigil, "eval", "--drift", "0.02", "--scenario", "passes"}, 2, "--drift requires --live"},
      {{vigil, "sim", "nosuchscenario", "--out", out}, 2, "unknown scenario 'nosuchscenario'"},
      {{vigil, "log", "info", (dir / "missing.log").string()}, 2, "File does not exist"},
      {{vigil, "log", "info", text}, 1, "not an SSL log file"},
      {{vigil, "replay", text, "--out", out}, 1, "not an SSL log file"},
      {{vigil, "config", "--config", text}, 1, "not a YAML map of tracker options"},
      {{vigil, "eval", "--capture", (dir / "missing").string()}, 1, "missing.sim_ball.csv: No such file or directory"},
      {{stereo, "stereo"}, 2, "--rig is required"},
      {{stereo, "stereo", "--rig", text, "--cam", "left=" + text, "--out", out}, 1, "vigil stereo: "},
  };
  for (const Case& c : cases) {
    testing::Child child(c.args);
    EXPECT_EQ(child.wait_exit(milliseconds(10000)), c.code) << c.args[1] << ": " << child.output();
    EXPECT_NE(child.output().find(c.says), std::string::npos) << c.args[1] << ": " << child.output();
  }
}

// Progress goes to a log file as plain lines, never as a bar's carriage
// returns (the test's pipe is not a terminal).
TEST(CliMessages, ProgressIsPlainLinesWhenNotOnATerminal) {
  const auto dir = testing::temp_dir("progress_lines");
  testing::Child sim({testing::vigil_binary(), "sim", "passes", "--duration", "3", "--out", (dir / "p.log").string()});
  ASSERT_EQ(sim.wait_exit(milliseconds(20000)), 0) << sim.output();
  EXPECT_EQ(sim.output().find('\r'), std::string::npos) << sim.output();
  EXPECT_NE(sim.output().find("simulating passes: 100 % (3/3 s"), std::string::npos) << sim.output();
}

}  // namespace
}  // namespace vigil
