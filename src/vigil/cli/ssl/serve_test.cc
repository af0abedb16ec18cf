// End to end, live: `vigil play` sends a simulated match to `vigil serve` over
// loopback multicast; the test listens to what serve publishes and checks
// the tracked frames: the protocol, a constant uuid, the rate, and that the
// ball and robots are where the simulator put them (each frame is predicted
// to the moment it was sent, so it is compared with the truth at its own
// timestamp). Ports 39470..39479 belong to this file.
#include "ssl_tracked.pb.h"
#include "vigil/ssl/eval/ground_truth.h"
#include "vigil/ssl/sim/ssl_scenario.h"
#include "vigil/ssl/sources/log/log_writer.h"
#include "vigil/ssl/sources/net/udp_multicast.h"
#include "vigil/ssl/sources/vision/vision_convert.h"
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include "ssl_vision_wrapper.pb.h"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <set>

namespace vigil {
namespace {

using std::chrono::milliseconds;

TEST(Serve, PublishesTrackedFramesLiveAtTheRequestedRate) {
  const auto dir = testing::temp_dir("serve");
  const std::string log_path = (dir / "passes.log").string();
  const sim::SimOutput s = sim::run_scenario(sim::scenario("passes", 21, 4.0));
  {
    log::LogWriter w(log_path);
    SSL_WrapperPacket g;
    ssl::to_geometry_data(s.geometry, *g.mutable_geometry());
    w.write(s.packets.front().receive_time_ns, log::MessageType::kVision2014, g.SerializeAsString());
    SSL_WrapperPacket p;
    for (const auto& pk : s.packets) {
      p.Clear();
      ssl::to_detection_frame(pk.frame, *p.mutable_detection());
      w.write(pk.receive_time_ns, log::MessageType::kVision2014, p.SerializeAsString());
    }
  }
  const std::string vision = testing::test_endpoint(39470);
  const std::string tracked = testing::test_endpoint(39471);

  net::ReceiverOptions ro;
  ro.endpoint = net::parse_endpoint(tracked);
  ro.interface = "lo";
  net::UdpReceiver listener(ro);

  testing::Child serve({testing::vigil_binary(), "serve", "--vision", vision, "--tracked", tracked, "--iface", "lo",
                        "--rate", "200", "--duration", "8", "--status", "1"});
  ASSERT_TRUE(serve.wait_for_output("vigil serve:", milliseconds(5000))) << serve.output();
  testing::Child play({testing::vigil_binary(), "play", log_path, "--to", vision, "--iface", "lo"});

  vigil::tracked::TrackerWrapperPacket packet;
  std::set<std::string> uuids;
  std::vector<double> ball_errors;
  std::size_t frames = 0, with_ball = 0;
  double first_rx = 0, last_rx = 0;
  net::Datagram dg;
  // The log lasts 4 s; listen that long and a little more.
  const auto deadline = testing::Clock::now() + milliseconds(4500);
  while (testing::Clock::now() < deadline) {
    if (!listener.receive(dg, milliseconds(100))) continue;
    ASSERT_TRUE(packet.ParseFromString(dg.payload));
    ASSERT_TRUE(packet.has_tracked_frame());
    uuids.insert(packet.uuid());
    EXPECT_EQ(packet.source_name(), "vigil");
    const auto& f = packet.tracked_frame();
    if (frames == 0) first_rx = ns_to_s(dg.receive_time_ns);
    last_rx = ns_to_s(dg.receive_time_ns);
    ++frames;
    // Score only while vision is flowing (the log lasts 4 s).
    const long k = s.truth.ball_at(f.timestamp(), 0.01);
    if (f.balls_size() > 0 && k >= 0) {
      ++with_ball;
      const Eigen::Vector2d p(f.balls(0).pos().x(), f.balls(0).pos().y());
      ball_errors.push_back((p - s.truth.balls[k].p_m.head<2>()).norm());
    }
  }
  ASSERT_TRUE(play.wait_exit(milliseconds(5000)).has_value()) << play.output();
  serve.signal(SIGINT);
  const auto rc = serve.wait_exit(milliseconds(5000));
  ASSERT_TRUE(rc.has_value()) << serve.output();
  EXPECT_EQ(*rc, 0) << serve.output();

  EXPECT_EQ(uuids.size(), 1u) << "one tracker instance, one uuid";
  ASSERT_GT(frames, 100u);
  const double rate = static_cast<double>(frames - 1) / (last_rx - first_rx);
  EXPECT_NEAR(rate, 200.0, 30.0) << frames << " frames in " << (last_rx - first_rx) << " s";
  ASSERT_GT(ball_errors.size(), 300u) << "frames with a ball and truth: " << with_ball;
  std::sort(ball_errors.begin(), ball_errors.end());
  const double median_m = ball_errors[ball_errors.size() / 2];
  const double p95_m = ball_errors[ball_errors.size() * 95 / 100];
  std::printf("served ball: median %.2f mm, p95 %.2f mm over %zu frames\n", 1e3 * median_m, 1e3 * p95_m,
              ball_errors.size());
  // Predicted to the send time and scored at the frame's timestamp: as
  // accurate as replay (2-3 mm median on this scenario).
  EXPECT_LT(median_m, 0.005) << serve.output();
  EXPECT_NE(serve.output().find("(0 undecodable"), std::string::npos) << serve.output();
  // A status line every second while it runs: what came from each camera,
  // what is tracked, what was bad.
  EXPECT_TRUE(std::regex_search(serve.output(), std::regex("vigil serve: [0-9]+ s: packets per camera 0: [1-9][0-9]*, "
                                                           "1: [1-9][0-9]*.*; 0 undecodable, 0 dropped; [1-9] ball hypotheses and "
                                                           "[1-9][0-9]* robots tracked")))
      << serve.output();
  // The clock it used, said in its summary: vigil's simulator does not drift.
  EXPECT_TRUE(std::regex_search(serve.output(), std::regex("vision clock -?[0-9.]+ s behind ours, [+-]0\\.0[0-9]{2} % drift, latency")))
      << serve.output();
}

}  // namespace
}  // namespace vigil
