// Real sockets on loopback only: multicast groups are joined on "lo" (or
// 127.0.0.1) and sent from "lo", so nothing leaves the machine. Multicast on
// lo works in this sandbox as it is (checked: join 224.5.23.2 on lo, send with
// IP_MULTICAST_IF = lo; no `ip link set lo multicast on` needed).
//
// Loopback multicast is shared by every process on the machine, so two test
// runs at once (two developers, or ctest -j) would hear each other: each
// process uses its own group 239.255.x.y (administratively scoped) made from
// its pid, and each test its own port (394xx). One test uses the real SSL
// group 224.5.23.2 and ignores datagrams that are not its own.
#include "vigil/ssl/sources/net/udp_multicast.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <stdexcept>
#include <string>

namespace vigil::net {
namespace {

using std::chrono::milliseconds;

/// prefix.x.y from the pid: no other process running now uses it.
std::string per_process_address(const std::string& prefix) {
  const auto pid = static_cast<unsigned>(getpid());
  return prefix + "." + std::to_string((pid >> 8) & 0xffu) + "." + std::to_string(pid & 0xffu);
}
std::string test_group() { return per_process_address("239.255"); }
/// Every 127/8 address is local on Linux.
std::string test_unicast() { return per_process_address("127.1"); }
constexpr milliseconds kWait{2000};  // generous: a loopback datagram takes microseconds

ReceiverOptions group_receiver(std::uint16_t port, std::string iface = "lo") {
  ReceiverOptions o;
  o.endpoint = {test_group(), port};
  o.interface = std::move(iface);
  return o;
}

SenderOptions group_sender(std::uint16_t port) {
  SenderOptions o;
  o.endpoint = {test_group(), port};
  o.interface = "lo";
  return o;
}

TimeNs now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

TEST(UdpMulticast, MulticastRoundTripOnLoopback) {
  UdpReceiver receiver(group_receiver(39410));
  UdpSender sender(group_sender(39410));
  const TimeNs before = now_ns();
  for (const std::string& payload : {std::string("first"), std::string("second"), std::string(1400, 'x')}) {
    ASSERT_TRUE(sender.send(payload)) << sender.last_error();
    Datagram d;
    ASSERT_TRUE(receiver.receive(d, kWait)) << "no datagram for " << payload.substr(0, 10);
    EXPECT_EQ(d.payload, payload);
    EXPECT_EQ(d.sender.rfind("127.0.0.1:", 0), 0u) << d.sender;
    EXPECT_GE(d.receive_time_ns, before - 1'000'000'000);
    EXPECT_LE(d.receive_time_ns, now_ns() + 1'000'000'000);
  }
  EXPECT_EQ(receiver.counters().datagrams, 3u);
  EXPECT_EQ(receiver.counters().oversized, 0u);
  EXPECT_EQ(sender.sent(), 3u);
  EXPECT_EQ(sender.failed(), 0u);
  EXPECT_GT(receiver.socket_buffer_bytes(), 0);
}

TEST(UdpMulticast, RealSslVisionGroupOnLoopback) {
  ReceiverOptions ro{.endpoint = {"224.5.23.2", 39409}, .interface = "lo"};
  UdpReceiver receiver(ro);
  UdpSender sender(SenderOptions{.endpoint = ro.endpoint, .interface = "lo"});
  const std::string mine = "vision from pid " + std::to_string(getpid());
  ASSERT_TRUE(sender.send(mine)) << sender.last_error();
  Datagram d;
  bool heard = false;
  for (int i = 0; i < 100 && !heard && receiver.receive(d, kWait); ++i) heard = d.payload == mine;
  EXPECT_TRUE(heard) << "joined 224.5.23.2 on lo but did not hear our own datagram";
}

void expect_delivered(UdpSender& sender, UdpReceiver& receiver, const std::string& payload) {
  ASSERT_TRUE(sender.send(payload)) << sender.last_error();
  Datagram d;
  ASSERT_TRUE(receiver.receive(d, kWait)) << "no datagram for " << payload;
  EXPECT_EQ(d.payload, payload);
}

TEST(UdpMulticast, InterfaceGivenAsAddress) {
  UdpReceiver receiver(group_receiver(39411, "127.0.0.1"));
  SenderOptions so = group_sender(39411);
  so.interface = "127.0.0.1";
  UdpSender sender(so);
  expect_delivered(sender, receiver, "by address");
}

TEST(UdpMulticast, UnicastRoundTrip) {
  const Endpoint unicast{test_unicast(), 39412};
  UdpReceiver receiver(ReceiverOptions{.endpoint = unicast});
  UdpSender sender(SenderOptions{.endpoint = unicast});
  expect_delivered(sender, receiver, "unicast");
}

TEST(UdpMulticast, ReceiveTimesOutPromptly) {
  UdpReceiver receiver(group_receiver(39413));
  Datagram d;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(receiver.receive(d, milliseconds(50)));
  const auto took = std::chrono::steady_clock::now() - start;
  EXPECT_GE(took, milliseconds(45));
  EXPECT_LT(took, milliseconds(1000));
  // A zero timeout only looks at what is queued.
  const auto start0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(receiver.receive(d, milliseconds(0)));
  EXPECT_LT(std::chrono::steady_clock::now() - start0, milliseconds(100));
  EXPECT_EQ(receiver.counters().datagrams, 0u);
}

TEST(UdpMulticast, OversizedDatagramIsCountedAndSkipped) {
  ReceiverOptions ro = group_receiver(39414);
  ro.max_datagram_bytes = 100;
  UdpReceiver receiver(ro);
  UdpSender sender(group_sender(39414));
  ASSERT_TRUE(sender.send(std::string(200, 'o')));
  ASSERT_TRUE(sender.send(std::string(100, 'e')));  // exactly the limit: fine
  ASSERT_TRUE(sender.send("small"));
  Datagram d;
  ASSERT_TRUE(receiver.receive(d, kWait));
  EXPECT_EQ(d.payload, std::string(100, 'e'));
  ASSERT_TRUE(receiver.receive(d, kWait));
  EXPECT_EQ(d.payload, "small");
  EXPECT_EQ(receiver.counters().oversized, 1u);
  EXPECT_EQ(receiver.counters().datagrams, 2u);
}

TEST(UdpMulticast, QueueOverflowIsCountedAsDropped) {
  ReceiverOptions ro = group_receiver(39421);
  ro.socket_buffer_bytes = 4096;  // a few datagrams fit, the rest overflow
  UdpReceiver receiver(ro);
  UdpSender sender(group_sender(39421));
  constexpr int kBurst = 200;
  for (int i = 0; i < kBurst; ++i) ASSERT_TRUE(sender.send(std::string(1000, 'd')));
  Datagram d;
  std::uint64_t got = 0;
  while (got < kBurst && receiver.receive(d, milliseconds(100))) ++got;
  ASSERT_LT(got, static_cast<std::uint64_t>(kBurst)) << "the small buffer did not overflow";
  // The kernel stamps its drop count on the datagrams queued after a drop.
  ASSERT_TRUE(sender.send("after"));
  ASSERT_TRUE(receiver.receive(d, kWait));
  EXPECT_EQ(d.payload, "after");
  EXPECT_EQ(receiver.counters().dropped, kBurst - got);
}

TEST(UdpMulticast, TwoReceiversOnOnePortBothReceive) {
  UdpReceiver a(group_receiver(39415));
  UdpReceiver b(group_receiver(39415));
  UdpSender sender(group_sender(39415));
  ASSERT_TRUE(sender.send("shared"));
  Datagram da, db;
  ASSERT_TRUE(a.receive(da, kWait));
  ASSERT_TRUE(b.receive(db, kWait));
  EXPECT_EQ(da.payload, "shared");
  EXPECT_EQ(db.payload, "shared");
}

TEST(UdpMulticast, WaitReadableNamesTheReadyReceiver) {
  UdpReceiver quiet(group_receiver(39416));
  UdpReceiver busy(group_receiver(39417));
  UdpSender sender(group_sender(39417));
  UdpReceiver* both[] = {&quiet, &busy};
  EXPECT_TRUE(wait_readable(both, milliseconds(20)).empty());
  ASSERT_TRUE(sender.send("ping"));
  const auto ready = wait_readable(both, kWait);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0], 1u);
  Datagram d;
  EXPECT_TRUE(busy.receive(d, milliseconds(0)));
  EXPECT_EQ(d.payload, "ping");
}

TEST(UdpMulticast, UnknownInterfaceIsNamedInTheError) {
  try {
    UdpReceiver receiver(group_receiver(39418, "nosuchif0"));
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("nosuchif0"), std::string::npos) << what;
    EXPECT_NE(what.find(test_group() + ":39418"), std::string::npos) << what;
  }
}

TEST(UdpMulticast, BadAddressInOptionsIsReported) {
  ReceiverOptions ro;
  ro.endpoint = {"300.0.0.1", 39419};
  try {
    UdpReceiver receiver(ro);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("300.0.0.1"), std::string::npos) << e.what();
  }
  SenderOptions so;
  so.endpoint = {"example.org", 39419};
  EXPECT_THROW(UdpSender sender(so), std::runtime_error);
}

TEST(UdpMulticast, SendToUnicastPortWithoutListenerDoesNotFail) {
  SenderOptions so;
  so.endpoint = {test_unicast(), 39420};
  UdpSender sender(so);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(sender.send("nobody listens")) << sender.last_error();
  EXPECT_EQ(sender.failed(), 0u);
}

TEST(ParseEndpoint, AcceptsAddressAndPort) {
  const Endpoint e = parse_endpoint("224.5.23.2:10006");
  EXPECT_EQ(e.address, "224.5.23.2");
  EXPECT_EQ(e.port, 10006);
  EXPECT_EQ(to_string(e), "224.5.23.2:10006");
  EXPECT_TRUE(is_multicast(e));
  EXPECT_FALSE(is_multicast(parse_endpoint("127.0.0.1:65535")));
  EXPECT_EQ(parse_endpoint("0.0.0.0:1").port, 1);
}

void expect_rejected(const std::string& text, const std::string& says) {
  try {
    parse_endpoint(text);
    ADD_FAILURE() << "accepted \"" << text << "\"";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("\"" + text + "\""), std::string::npos) << what;
    EXPECT_NE(what.find(says), std::string::npos) << "for \"" << text << "\": " << what;
  }
}

TEST(ParseEndpoint, RejectsWithClearMessages) {
  expect_rejected("224.5.23.2", "expected ADDR:PORT");
  expect_rejected(":10006", "address before ':' is missing");
  expect_rejected("224.5.23.2:", "port after ':' is missing");
  expect_rejected("224.5.23.2:0", "outside 1..65535");
  expect_rejected("224.5.23.2:65536", "outside 1..65535");
  expect_rejected("224.5.23.2:99999999999999999999", "outside 1..65535");
  expect_rejected("224.5.23.2:10a", "not a number");
  expect_rejected("224.5.23.2:-1", "not a number");
  expect_rejected("localhost:10006", "not a dotted IPv4 address");
  expect_rejected("224.5.23:10006", "not a dotted IPv4 address");
  expect_rejected("256.5.23.2:10006", "not a dotted IPv4 address");
  expect_rejected("224.5.23.2.1:10006", "not a dotted IPv4 address");
  expect_rejected("224..23.2:10006", "not a dotted IPv4 address");
  expect_rejected("224.005.23.2:10006", "not a dotted IPv4 address");
  expect_rejected("[::1]:10006", "not a dotted IPv4 address");
}

}  // namespace
}  // namespace vigil::net
