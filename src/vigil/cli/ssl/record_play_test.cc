// End to end: `vigil play` sends a generated log over loopback multicast
// (joined on "lo", which works in this sandbox as it is), `vigil record` runs
// as a child process and writes what it hears; the recording must hold the
// same payloads in the same order with increasing Unix receive times. Every
// child runs under a timeout and is killed if it overstays, so no test can
// hang. Loopback multicast is shared by all processes on the machine, so the
// group is 239.255.x.y made from our pid (two test runs at once would
// otherwise record each other); ports 39450..39459 belong to this file.
#include "ssl_vision_wrapper.pb.h"
#include "vigil/ssl/sources/log/log_reader.h"
#include "vigil/ssl/sources/log/log_writer.h"
#include "vigil/ssl/sources/net/udp_multicast.h"
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace vigil {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

using testing::Child;
using testing::test_endpoint;
using testing::test_unicast;

TimeNs unix_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string detection_packet(int i) {
  SSL_WrapperPacket w;
  auto* d = w.mutable_detection();
  d->set_frame_number(static_cast<std::uint32_t>(i / 4));
  d->set_t_capture(100.0 + i / 240.0);
  d->set_t_sent(100.0 + i / 240.0 + 0.004);
  d->set_camera_id(static_cast<std::uint32_t>(i % 4));
  auto* ball = d->add_balls();
  ball->set_confidence(0.9f);
  ball->set_x(static_cast<float>(10 * i));
  ball->set_y(-static_cast<float>(i));
  ball->set_pixel_x(1.0f);
  ball->set_pixel_y(2.0f);
  for (int id = 0; id < 3; ++id) {
    auto* r = (id % 2 == 0 ? d->add_robots_blue() : d->add_robots_yellow());
    r->set_confidence(1.0f);
    r->set_robot_id(static_cast<std::uint32_t>(id));
    r->set_x(static_cast<float>(100 * id + i));
    r->set_y(50.0f);
    r->set_orientation(0.1f * static_cast<float>(i));
    r->set_pixel_x(0.0f);
    r->set_pixel_y(0.0f);
  }
  w.set_source(SSL_SOURCE_SSL_VISION);
  return w.SerializeAsString();
}

std::string geometry_packet() {
  SSL_WrapperPacket w;
  auto* field = w.mutable_geometry()->mutable_field();
  field->set_field_length(12000);
  field->set_field_width(9000);
  field->set_goal_width(1800);
  field->set_goal_depth(180);
  field->set_boundary_width(300);
  auto* line = field->add_field_lines();
  line->set_name("TopTouchLine");
  line->mutable_p1()->set_x(-6000);
  line->mutable_p1()->set_y(4500);
  line->mutable_p2()->set_x(6000);
  line->mutable_p2()->set_y(4500);
  line->set_thickness(10);
  auto* calib = w.mutable_geometry()->add_calib();
  calib->set_camera_id(0);
  calib->set_focal_length(500);
  calib->set_principal_point_x(390);
  calib->set_principal_point_y(290);
  calib->set_distortion(0.1f);
  calib->set_q0(0.7f);
  calib->set_q1(-0.7f);
  calib->set_q2(0.0f);
  calib->set_q3(0.0f);
  calib->set_tx(0);
  calib->set_ty(0);
  calib->set_tz(3500);
  return w.SerializeAsString();
}

const std::string kGarbage = "not a protobuf \xff\xff";  // fails to parse as SSL_WrapperPacket

struct Sent {
  std::string payload;
  std::int32_t recorded_type;  // what the recorder should store it as
};

/// Writes n vision records (geometry every 50th, one garbage payload) spaced
/// by spacing_ns, plus one tracked record that `play` must skip by default.
std::vector<Sent> write_source_log(const std::string& path, int n, TimeNs spacing_ns) {
  log::LogWriter writer(path);
  std::vector<Sent> sent;
  const TimeNs t0 = 1'700'000'000'000'000'000;
  for (int i = 0; i < n; ++i) {
    const TimeNs t = t0 + i * spacing_ns;
    if (i == n / 2) writer.write(t, log::MessageType::kTracker2020, "tracked frame, not played");
    Sent s{i % 50 == 0 ? geometry_packet() : detection_packet(i), 4};
    if (i == n / 3) s = {kGarbage, 1};
    writer.write(t, log::MessageType::kVision2014, s.payload);
    sent.push_back(std::move(s));
  }
  writer.close();
  return sent;
}

struct Recording {
  std::vector<log::LogRecord> records;
  std::optional<log::LogProblem> problem;
};

Recording read_log(const std::string& path) {
  log::LogReader reader(path);
  Recording out;
  log::LogRecord r;
  while (reader.next(r)) out.records.push_back(r);
  out.problem = reader.problem();
  return out;
}

std::string problem_text(const Recording& r) { return r.problem ? r.problem->message : ""; }

std::vector<std::string> record_args(std::uint16_t port, const std::string& out, std::vector<std::string> extra) {
  std::vector<std::string> args = {testing::vigil_binary(), "record", "--vision", test_endpoint(port), "--iface", "lo",
                                   "--out", out};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

/// `vigil record` on test_endpoint(port) (joined on lo) writing a fresh
/// recorded.log, and a sender that reaches it.
struct LiveRecorder {
  LiveRecorder(const std::string& name, std::uint16_t port, std::vector<std::string> extra = {})
      : log_path(testing::temp_dir(name) / "recorded.log"),
        child(record_args(port, log_path, std::move(extra))),
        sender({net::parse_endpoint(test_endpoint(port)), "lo"}) {}
  /// True once the recorder says it listens (its sockets are joined).
  bool ready() { return child.wait_for_output("recording", milliseconds(5000)); }

  std::string log_path;
  Child child;
  net::UdpSender sender;
};

// --- tests ----------------------------------------------------------------------

TEST(RecordPlay, RecordingHoldsWhatPlaySent) {
  const std::string source = testing::temp_dir("record_play") / "source.log";
  const auto sent = write_source_log(source, 300, 2'000'000);  // 0.6 s of log, 60 ms at speed 10

  LiveRecorder live("record_play", 39450, {"--max-packets", "300", "--duration", "20"});
  Child& recorder = live.child;
  ASSERT_TRUE(live.ready()) << recorder.output();
  const TimeNs before = unix_now_ns();

  Child player({testing::vigil_binary(), "play", source, "--to", test_endpoint(39450), "--iface", "lo", "--speed", "10"});
  ASSERT_EQ(player.wait_exit(milliseconds(10000)), 0) << player.output();
  EXPECT_NE(player.output().find("sent 300 records"), std::string::npos) << player.output();
  EXPECT_NE(player.output().find("skipped 1 records"), std::string::npos) << player.output();

  const auto recorder_exit = recorder.wait_exit(milliseconds(5000));  // --max-packets ends it
  ASSERT_EQ(recorder_exit, 0) << recorder.output();
  EXPECT_NE(recorder.output().find("stopped by --max-packets 300"), std::string::npos) << recorder.output();
  EXPECT_NE(recorder.output().find("1 undecodable"), std::string::npos) << recorder.output();
  const TimeNs after = unix_now_ns();

  const Recording got = read_log(live.log_path);
  EXPECT_FALSE(got.problem) << problem_text(got);
  ASSERT_EQ(got.records.size(), sent.size());
  TimeNs previous = before;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    const auto& r = got.records[i];
    ASSERT_EQ(r.payload, sent[i].payload) << "record " << i;
    EXPECT_EQ(r.type, sent[i].recorded_type) << "record " << i;
    EXPECT_GE(r.receive_time_ns, previous) << "record " << i;
    previous = r.receive_time_ns;
  }
  EXPECT_LE(previous, after);
  // At speed 10 the 0.6 s of log take about 60 ms; as fast as possible would be far less.
  EXPECT_GE(got.records.back().receive_time_ns - got.records.front().receive_time_ns, 50'000'000);
}

TEST(RecordPlay, SigintStopsTheRecorderCleanly) {
  LiveRecorder live("record_sigint", 39451);
  Child& recorder = live.child;
  ASSERT_TRUE(live.ready()) << recorder.output();
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(live.sender.send(detection_packet(i)));
  recorder.signal(SIGINT);  // the datagrams are queued already: none may be lost
  ASSERT_EQ(recorder.wait_exit(milliseconds(5000)), 0) << recorder.output();
  EXPECT_NE(recorder.output().find("stopped by SIGINT"), std::string::npos) << recorder.output();
  const Recording got = read_log(live.log_path);
  EXPECT_FALSE(got.problem) << problem_text(got);
  ASSERT_EQ(got.records.size(), 20u) << recorder.output();
  for (int i = 0; i < 20; ++i) EXPECT_EQ(got.records[static_cast<std::size_t>(i)].payload, detection_packet(i));
}

TEST(RecordPlay, KilledRecorderLosesAtMostTheLastSecond) {
  LiveRecorder live("record_killed", 39452);
  Child& recorder = live.child;
  ASSERT_TRUE(live.ready()) << recorder.output();
  constexpr int kPackets = 150;  // one every 10 ms: 1.5 s
  std::vector<Clock::time_point> sent_at;
  const auto start = Clock::now();
  for (int i = 0; i < kPackets; ++i) {
    std::this_thread::sleep_until(start + i * milliseconds(10));
    ASSERT_TRUE(live.sender.send(detection_packet(i)));
    sent_at.push_back(Clock::now());
  }
  const auto killed_at = Clock::now();
  recorder.signal(SIGKILL);
  ASSERT_EQ(recorder.wait_exit(milliseconds(5000)), 128 + SIGKILL) << recorder.output();

  const Recording got = read_log(live.log_path);  // at most a cut last record
  std::size_t older_than_a_second = 0;
  while (older_than_a_second < sent_at.size() && sent_at[older_than_a_second] <= killed_at - milliseconds(1000)) {
    ++older_than_a_second;
  }
  ASSERT_GT(older_than_a_second, 0u);
  EXPECT_GE(got.records.size(), older_than_a_second)
      << "of " << kPackets << " sent, " << older_than_a_second << " more than 1 s before the kill; log problem: "
      << problem_text(got);
  ASSERT_LE(got.records.size(), sent_at.size());
  for (std::size_t i = 0; i < got.records.size(); ++i) {
    ASSERT_EQ(got.records[i].payload, detection_packet(static_cast<int>(i))) << "record " << i;
  }
}

TEST(RecordPlay, PlayingATruncatedLogSendsItsGoodRecordsAndSaysWhere) {
  const auto dir = testing::temp_dir("play_truncated");
  const std::string source = dir / "cut.log";
  {
    log::LogWriter writer(source);
    for (int i = 0; i < 50; ++i) writer.write(1'700'000'000'000'000'000 + i * 1000, log::MessageType::kVision2014, detection_packet(i));
  }
  std::filesystem::resize_file(source, std::filesystem::file_size(source) - 10);  // cut the last record

  net::ReceiverOptions ro;
  ro.endpoint = net::parse_endpoint(test_unicast(39453));  // unicast works the same way
  net::UdpReceiver receiver(ro);
  Child player({testing::vigil_binary(), "play", source, "--to", test_unicast(39453), "--speed", "0"});
  ASSERT_EQ(player.wait_exit(milliseconds(10000)), 0) << player.output();
  EXPECT_NE(player.output().find("sent 49 records"), std::string::npos) << player.output();
  EXPECT_NE(player.output().find("damaged at byte"), std::string::npos) << player.output();
  net::Datagram d;
  for (int i = 0; i < 49; ++i) {
    ASSERT_TRUE(receiver.receive(d, milliseconds(2000))) << "datagram " << i;
    EXPECT_EQ(d.payload, detection_packet(i));
  }
  EXPECT_FALSE(receiver.receive(d, milliseconds(50)));
}

TEST(RecordPlay, PlayLoopsUntilStopped) {
  const auto dir = testing::temp_dir("play_loop");
  const std::string source = dir / "short.log";
  write_source_log(source, 10, 1'000'000);
  net::ReceiverOptions ro;
  ro.endpoint = net::parse_endpoint(test_endpoint(39454));
  ro.interface = "lo";
  net::UdpReceiver receiver(ro);
  Child player({testing::vigil_binary(), "play", source, "--to", test_endpoint(39454), "--iface", "lo", "--loop"});
  net::Datagram d;
  int received = 0;
  const auto deadline = Clock::now() + milliseconds(5000);
  while (received < 25 && Clock::now() < deadline) received += receiver.receive(d, milliseconds(100)) ? 1 : 0;
  EXPECT_GE(received, 25) << "three passes of 10 records expected";
  player.signal(SIGINT);
  ASSERT_EQ(player.wait_exit(milliseconds(5000)), 0) << player.output();
  EXPECT_NE(player.output().find("passes"), std::string::npos) << player.output();
  EXPECT_NE(player.output().find("stopped by SIGINT"), std::string::npos) << player.output();
}

TEST(RecordPlay, BadArgumentsAreExplained) {
  const auto dir = testing::temp_dir("record_play_args");
  Child bad_endpoint({testing::vigil_binary(), "record", "--vision", "224.5.23.2", "--out", dir / "x.log"});
  EXPECT_NE(bad_endpoint.wait_exit(milliseconds(5000)).value_or(0), 0);
  EXPECT_NE(bad_endpoint.output().find("expected ADDR:PORT"), std::string::npos) << bad_endpoint.output();

  Child no_such_iface({testing::vigil_binary(), "record", "--vision", test_endpoint(39456), "--iface", "nosuchif0",
                       "--out", dir / "z.log"});
  EXPECT_EQ(no_such_iface.wait_exit(milliseconds(5000)), 1);
  EXPECT_NE(no_such_iface.output().find("nosuchif0"), std::string::npos) << no_such_iface.output();

  const std::string not_a_log = dir / "not_a_log.txt";
  { std::ofstream(not_a_log) << "hello\n"; }
  Child play_text({testing::vigil_binary(), "play", not_a_log, "--to", test_unicast(39457)});
  EXPECT_EQ(play_text.wait_exit(milliseconds(5000)), 1);
  EXPECT_NE(play_text.output().find(not_a_log), std::string::npos) << play_text.output();
}

}  // namespace
}  // namespace vigil
