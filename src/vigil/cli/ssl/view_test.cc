// The live view through the CLI, on loopback: `vigil serve --http` serves
// its page and streams the tracker's state over a WebSocket to ten viewers
// at once and a stalled one, while it publishes tracked frames at its rate;
// hostile requests get an error and the server keeps serving. `vigil
// replay --view` is paced and follows the page's controls.
#include "ssl_tracked.pb.h"
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"
#include "vigil/ssl/sources/net/udp_multicast.h"

#include <civetweb.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace vigil {
namespace {

using std::chrono::milliseconds;

// One browser's end of the stream: counts the states and keeps the last.
struct Viewer {
  std::atomic<int> messages{0};
  std::mutex mutex;
  std::string last;
  mg_connection* conn = nullptr;

  static int on_data(mg_connection*, int bits, char* data, std::size_t len, void* self) {
    auto& v = *static_cast<Viewer*>(self);
    if ((bits & 0xf) == 0x1) {
      std::lock_guard lock(v.mutex);
      v.last.assign(data, len);
      ++v.messages;
    }
    return 1;
  }
  void connect(int port) {
    char error[256] = "";
    conn = mg_connect_websocket_client("127.0.0.1", port, 0, error, sizeof error, "/stream", nullptr, &on_data,
                                       nullptr, this);
    ASSERT_NE(conn, nullptr) << error;
  }
  ~Viewer() {
    if (conn != nullptr) mg_close_connection(conn);
  }
};

// A TCP connection to 127.0.0.1:port, or -1. rcvbuf > 0 shrinks the
// receive buffer first (a client that reads slowly fills it soon).
int connect_loopback(int port, int rcvbuf = 0) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (rcvbuf > 0) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// A raw HTTP exchange: what a hostile client can send.
std::string raw_request(int port, const std::string& bytes) {
  const int fd = connect_loopback(port);
  if (fd < 0) return "connect failed";
  timeval tv{2, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
    if (n <= 0) break;  // the server may close on garbage before reading it all
    off += static_cast<std::size_t>(n);
  }
  std::string reply;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) reply.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  return reply;
}

std::string fmt_double(double x) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6f", x);
  return b;
}

int status_of(const std::string& reply) {
  std::smatch m;
  return std::regex_search(reply, m, std::regex("^HTTP/1\\.[01] ([0-9]{3})")) ? std::stoi(m[1].str()) : 0;
}

TEST(LiveView, ServesThePageAndStreamsTheStateToManyViewers) {
  const auto dir = testing::temp_dir("live_view");
  const std::string log = (dir / "passes.log").string();
  testing::Child sim({testing::vigil_binary(), "sim", "passes", "--seed", "3", "--duration", "6", "--out", log,
                      "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(20000)), 0) << sim.output();

  const std::string vision = testing::test_endpoint(39480), tracked = testing::test_endpoint(39481);
  net::ReceiverOptions ro;
  ro.endpoint = net::parse_endpoint(tracked);
  ro.interface = "lo";
  net::UdpReceiver listener(ro);
  testing::Child serve({testing::vigil_binary(), "serve", "--vision", vision, "--tracked", tracked, "--iface", "lo",
                        "--rate", "100", "--duration", "9", "--http", "127.0.0.1:0"});
  ASSERT_TRUE(serve.wait_for_output("live view at", milliseconds(5000))) << serve.output();
  ASSERT_TRUE(serve.wait_for_output("vigil serve: vision", milliseconds(5000))) << serve.output();
  std::smatch m;
  const std::string out = serve.output();
  ASSERT_TRUE(std::regex_search(out, m, std::regex("live view at http://127\\.0\\.0\\.1:([0-9]+)/"))) << out;
  const int port = std::stoi(m[1].str());

  // The page itself.
  const std::string page = raw_request(port, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(status_of(page), 200) << page.substr(0, 200);
  EXPECT_NE(page.find("<canvas id=\"canvas\">"), std::string::npos);
  EXPECT_NE(page.find("new WebSocket"), std::string::npos);

  // Ten viewers, and one that completes the handshake but never reads.
  std::vector<std::unique_ptr<Viewer>> viewers;
  for (int i = 0; i < 10; ++i) {
    viewers.push_back(std::make_unique<Viewer>());
    viewers.back()->connect(port);
  }
  const int stalled = connect_loopback(port, 4096);
  ASSERT_GE(stalled, 0);
  {
    const std::string hello =
        "GET /stream HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
    ASSERT_EQ(::send(stalled, hello.data(), hello.size(), MSG_NOSIGNAL), static_cast<ssize_t>(hello.size()));
  }

  testing::Child play({testing::vigil_binary(), "play", log, "--to", vision, "--iface", "lo"});
  // Count the tracked frames the tracker publishes while the viewers watch.
  vigil::tracked::TrackerWrapperPacket packet;
  net::Datagram dg;
  std::size_t frames = 0;
  double first_rx = 0, last_rx = 0;
  const auto deadline = testing::Clock::now() + milliseconds(5000);
  while (testing::Clock::now() < deadline) {
    if (!listener.receive(dg, milliseconds(100))) continue;
    ASSERT_TRUE(packet.ParseFromString(dg.payload));
    if (frames == 0) first_rx = ns_to_s(dg.receive_time_ns);
    last_rx = ns_to_s(dg.receive_time_ns);
    ++frames;
  }
  const double seconds = last_rx - first_rx;
  ASSERT_GT(seconds, 3.0);
  std::printf("tracked frames: %.1f Hz with 10 viewers and a stalled one\n", static_cast<double>(frames - 1) / seconds);
  // The tracker keeps its rate with eleven viewers, one of them stalled.
  EXPECT_NEAR(static_cast<double>(frames - 1) / seconds, 100.0, 10.0) << frames << " frames in " << seconds << " s";

  for (const auto& v : viewers) {
    const double rate = v->messages / seconds;
    std::printf("viewer: %.1f updates/s\n", rate);
    EXPECT_GT(rate, 30.0) << "each viewer gets the stream";
    EXPECT_LT(rate, 66.0) << "at most 60 updates per second";
    std::lock_guard lock(v->mutex);
    const nlohmann::json s = nlohmann::json::parse(v->last);
    EXPECT_EQ(s["source"]["mode"], "live");
    EXPECT_GE(s["cameras"].size(), 2u) << "each camera's raw detections";
    EXPECT_GT(s["robots"].size(), 0u);
    ASSERT_GT(s["balls"].size(), 0u);
    EXPECT_EQ(s["balls"][0]["cov"].size(), 3u) << "the primary ball's covariance";
    EXPECT_GT(s["field"]["length"].get<int>(), 1000);
  }

  // Hostile requests: answered with an error, and the page is still served.
  EXPECT_EQ(status_of(raw_request(port, "GET /../../etc/passwd HTTP/1.1\r\nHost: x\r\n\r\n")) / 100, 4);
  EXPECT_EQ(status_of(raw_request(port, "DELETE / HTTP/1.1\r\nHost: x\r\n\r\n")), 405);
  raw_request(port, std::string(200000, 'A'));                                   // no request line
  raw_request(port, "GET / HTTP/1.1\r\nX: " + std::string(100000, 'x') + "\r\n\r\n");  // a huge header
  raw_request(port, std::string("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03", 11));  // a TLS hello
  EXPECT_EQ(status_of(raw_request(port, "GET / HTTP/1.1\r\nHost: x\r\n\r\n")), 200);
  const int before = viewers.front()->messages;
  std::this_thread::sleep_for(milliseconds(300));
  EXPECT_GT(viewers.front()->messages, before) << "viewers still stream after the hostile requests";

  ::close(stalled);
  ASSERT_TRUE(play.wait_exit(milliseconds(10000)).has_value()) << play.output();
  viewers.clear();
  serve.signal(SIGINT);
  const auto rc = serve.wait_exit(milliseconds(15000));
  ASSERT_TRUE(rc.has_value()) << serve.output();
  EXPECT_EQ(*rc, 0) << serve.output();
  EXPECT_NE(serve.output().find("live view:"), std::string::npos) << serve.output();
}

TEST(LiveView, AnAddressInUseIsAClearError) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  const std::string taken = "127.0.0.1:" + std::to_string(ntohs(addr.sin_port));
  testing::Child serve({testing::vigil_binary(), "serve", "--vision", testing::test_endpoint(39482), "--tracked",
                        testing::test_endpoint(39483), "--iface", "lo", "--duration", "2", "--http", taken});
  const auto rc = serve.wait_exit(milliseconds(10000));
  ::close(fd);
  ASSERT_TRUE(rc.has_value());
  EXPECT_NE(*rc, 0);
  EXPECT_NE(serve.output().find("cannot listen on " + taken), std::string::npos) << serve.output();
}

// `vigil replay --view`: paced at real time, and the page's controls
// (pause, step, seek, speed) drive it; messages it cannot read are counted.
TEST(LiveView, ReplayIsPacedAndFollowsThePagesControls) {
  const auto dir = testing::temp_dir("live_view_replay");
  const std::string log = (dir / "passes.log").string();
  testing::Child sim({testing::vigil_binary(), "sim", "passes", "--seed", "4", "--duration", "8", "--out", log,
                      "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(20000)), 0) << sim.output();
  testing::Child replay({testing::vigil_binary(), "replay", log, "--view", "--http", "127.0.0.1:0"});
  ASSERT_TRUE(replay.wait_for_output("(Ctrl-C ends)", milliseconds(10000))) << replay.output();
  std::smatch m;
  const std::string out = replay.output();
  ASSERT_TRUE(std::regex_search(out, m, std::regex("live view at http://127\\.0\\.0\\.1:([0-9]+)/"))) << out;
  Viewer v;
  v.connect(std::stoi(m[1].str()));
  auto state = [&] {
    std::lock_guard lock(v.mutex);
    return v.last.empty() ? nlohmann::json() : nlohmann::json::parse(v.last);
  };
  auto send = [&](const std::string& text) {
    ASSERT_GT(mg_websocket_client_write(v.conn, 0x1, text.data(), text.size()), 0);
  };
  auto elapsed = [&](const nlohmann::json& s) { return s["t"].get<double>() - s["source"]["from"].get<double>(); };
  const auto t0 = testing::Clock::now();
  std::this_thread::sleep_for(milliseconds(1500));
  nlohmann::json s = state();
  ASSERT_TRUE(s.is_object()) << "no state after 1.5 s";
  EXPECT_EQ(s["source"]["mode"], "replay");
  const double wall = std::chrono::duration<double>(testing::Clock::now() - t0).count();
  EXPECT_NEAR(elapsed(s), wall, 0.5) << "paced at real time";

  send(R"({"cmd":"pause"})");
  std::this_thread::sleep_for(milliseconds(500));
  const double paused_at = elapsed(state());
  std::this_thread::sleep_for(milliseconds(700));
  s = state();
  EXPECT_TRUE(s["source"]["paused"].get<bool>());
  EXPECT_EQ(elapsed(s), paused_at) << "paused: time stands";

  for (int i = 0; i < 3; ++i) send(R"({"cmd":"step"})");
  std::this_thread::sleep_for(milliseconds(600));
  const double stepped = elapsed(state());
  EXPECT_GT(stepped, paused_at) << "three steps move on";
  EXPECT_LT(stepped, paused_at + 0.1) << "by a few frames";

  send(R"({"cmd":"seek","t":)" + fmt_double(s["source"]["from"].get<double>() + 5.0) + "}");
  std::this_thread::sleep_for(milliseconds(600));
  s = state();
  EXPECT_NEAR(elapsed(s), 5.0, 0.05) << "seek";
  EXPECT_GT(s["balls"].size(), 0u) << "the tracker, re-run to the seek, has the ball";

  send("not json");
  send(R"({"cmd":"fly"})");
  send(R"({"cmd":"speed","value":0})");
  send(R"({"cmd":"play"})");
  std::this_thread::sleep_for(milliseconds(1500));
  s = state();
  EXPECT_NEAR(s["t"].get<double>(), s["source"]["to"].get<double>(), 1e-3) << "as fast as it goes: at the end";
  EXPECT_TRUE(s["source"]["paused"].get<bool>()) << "the end pauses";

  replay.signal(SIGINT);
  const auto rc = replay.wait_exit(milliseconds(10000));
  ASSERT_TRUE(rc.has_value()) << replay.output();
  EXPECT_EQ(*rc, 0) << replay.output();
  EXPECT_NE(replay.output().find("(2 not understood)"), std::string::npos) << replay.output();
}

// `vigil view`: a viewer only, beside any tracker. Here vigil serve is the
// tracker; the view shows the vision it hears and the frames serve sends.
TEST(LiveView, ViewShowsAnyVisionAndAnyTrackersFrames) {
  const auto dir = testing::temp_dir("live_view_view");
  const std::string log = (dir / "passes.log").string();
  testing::Child sim({testing::vigil_binary(), "sim", "passes", "--seed", "5", "--duration", "5", "--out", log,
                      "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(20000)), 0) << sim.output();
  const std::string vision = testing::test_endpoint(39484), tracked = testing::test_endpoint(39485);
  testing::Child serve({testing::vigil_binary(), "serve", "--vision", vision, "--tracked", tracked, "--iface", "lo",
                        "--rate", "50", "--duration", "8"});
  testing::Child view({testing::vigil_binary(), "view", "--vision", vision, "--tracked", tracked, "--iface", "lo",
                       "--http", "127.0.0.1:0", "--duration", "8"});
  ASSERT_TRUE(serve.wait_for_output("vigil serve: vision", milliseconds(5000))) << serve.output();
  ASSERT_TRUE(view.wait_for_output("in the live view at", milliseconds(5000))) << view.output();
  std::smatch m;
  const std::string out = view.output();
  ASSERT_TRUE(std::regex_search(out, m, std::regex("live view at http://127\\.0\\.0\\.1:([0-9]+)/"))) << out;
  Viewer v;
  v.connect(std::stoi(m[1].str()));
  testing::Child play({testing::vigil_binary(), "play", log, "--to", vision, "--iface", "lo"});
  std::this_thread::sleep_for(milliseconds(3000));
  nlohmann::json s;
  {
    std::lock_guard lock(v.mutex);
    ASSERT_FALSE(v.last.empty()) << view.output();
    s = nlohmann::json::parse(v.last);
  }
  EXPECT_EQ(s["source"]["mode"], "view");
  EXPECT_EQ(s["source"]["tracker"], "vigil") << "the tracked frames' source_name";
  EXPECT_GE(s["cameras"].size(), 2u) << "the vision it heard";
  EXPECT_GT(s["robots"].size(), 0u) << "the tracker's robots";
  EXPECT_GT(s["balls"].size(), 0u) << "the tracker's ball";
  EXPECT_GT(v.messages.load(), 60) << "streamed";
  ASSERT_TRUE(play.wait_exit(milliseconds(10000)).has_value());
  const auto rc = view.wait_exit(milliseconds(15000));
  ASSERT_TRUE(rc.has_value()) << view.output();
  EXPECT_EQ(*rc, 0) << view.output();
  EXPECT_NE(view.output().find("(0 undecodable"), std::string::npos) << view.output();
  serve.wait_exit(milliseconds(15000));
}

}  // namespace
}  // namespace vigil
