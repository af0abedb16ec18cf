// The client examples of docs/match-day.md, run against a real `vigil
// serve` on loopback multicast while `vigil play` sends it a simulated
// match: each must print frames from source "vigil" with a ball and both
// teams' robots. The Python one runs with Debian's python3 and its
// python3-protobuf (scripts/deps.sh installs both).
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <regex>
#include <sstream>

namespace vigil {
namespace {

using std::chrono::milliseconds;

std::string simulated_log() {
  const std::string log = testing::temp_file("clients", "passes.log");
  testing::Child sim({testing::vigil_binary(), "sim", "passes", "--seed", "2", "--duration", "6", "--out", log,
                      "--quiet"});
  EXPECT_EQ(sim.wait_exit(milliseconds(20000)), 0) << sim.output();
  return log;
}

/// Runs a client for 40 frames beside serve and play; returns its output.
std::string run_client(std::vector<std::string> client, std::uint16_t port) {
  const std::string vision = testing::test_endpoint(port), tracked = testing::test_endpoint(port + 1);
  testing::Child serve({testing::vigil_binary(), "serve", "--vision", vision, "--tracked", tracked, "--iface", "lo",
                        "--rate", "50", "--duration", "15"});
  EXPECT_TRUE(serve.wait_for_output("vigil serve: vision", milliseconds(5000))) << serve.output();
  client.insert(client.end(), {tracked, "--iface", "127.0.0.1", "--count", "40", "--source", "vigil"});
  testing::Child c(client);
  std::this_thread::sleep_for(milliseconds(500));  // joined before the frames come
  testing::Child play({testing::vigil_binary(), "play", simulated_log(), "--to", vision, "--iface", "lo"});
  const auto rc = c.wait_exit(milliseconds(20000));
  EXPECT_EQ(rc, 0) << c.output();
  serve.signal(SIGINT);
  serve.wait_exit(milliseconds(5000));
  return c.output();
}

void expect_frames(const std::string& out) {
  std::istringstream in(out);
  std::string line;
  int frames = 0, with_ball = 0;
  const std::regex frame("^frame [0-9]+ t=[0-9.]+ source=vigil (ball=-?[0-9.]+,-?[0-9.]+,-?[0-9.]+ vel=\\S+|ball=none) "
                         "robots=([0-9]+) yellow,([0-9]+) blue$");
  std::smatch m;
  while (std::getline(in, line)) {
    if (!std::regex_match(line, m, frame)) continue;
    ++frames;
    if (line.find("ball=none") == std::string::npos && std::stoi(m[2]) > 0 && std::stoi(m[3]) > 0) ++with_ball;
  }
  EXPECT_EQ(frames, 40) << out;
  EXPECT_GE(with_ball, 30) << "a ball and both teams in most frames:\n" << out;
}

TEST(ClientExamples, TheCppClientReadsServesFrames) {
  expect_frames(run_client({VIGIL_TRACKED_CLIENT}, 39500));
}

TEST(ClientExamples, ThePythonClientReadsServesFrames) {
  testing::Child probe({"/usr/bin/python3", "-c", "import google.protobuf"});
  if (probe.wait_exit(milliseconds(10000)) != 0)
    GTEST_SKIP() << "Debian's python3-protobuf is missing (scripts/deps.sh installs it): " << probe.output();
  expect_frames(run_client({"/usr/bin/python3", std::string(VIGIL_SOURCE_DIR) + "/examples/clients/tracked_client.py"},
                           39502));
}

}  // namespace
}  // namespace vigil
