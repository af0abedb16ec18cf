// A team's AI reading vigil (or any tracker) the way it reads the league's
// tracker: join the tracked-frame multicast group, parse each datagram as a
// TrackerWrapperPacket (proto/ssl_tracked.proto), use the frame. Plain
// POSIX sockets and protobuf, nothing of vigil's own, so it can be copied
// into any code base.
//
//   tracked_client [GROUP:PORT] [--iface IPV4] [--count N] [--source NAME]
//
// Prints one line per frame: its timestamp, the tracker's name, the first
// ball (position m, velocity m/s) and the robots per team.
#include "ssl_tracked.pb.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

int main(int argc, char** argv) {
  std::string group = "224.5.23.2", iface = "0.0.0.0", only_source;
  int port = 10010;
  long count = -1;  // frames to print; -1: until killed
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--iface" && i + 1 < argc) {
      iface = argv[++i];
    } else if (arg == "--count" && i + 1 < argc) {
      count = std::atol(argv[++i]);
    } else if (arg == "--source" && i + 1 < argc) {
      only_source = argv[++i];
    } else if (arg.find(':') != std::string::npos && arg[0] != '-') {
      group = arg.substr(0, arg.find(':'));
      port = std::atoi(arg.c_str() + arg.find(':') + 1);
    } else {
      std::fprintf(stderr, "usage: %s [GROUP:PORT] [--iface IPV4] [--count N] [--source NAME]\n", argv[0]);
      return 2;
    }
  }

  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  const int yes = 1;
  // Other trackers and the autoreferees listen on the same group and port.
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  setsockopt(fd, SOL_SOCKET, SO_REUSEPORT, &yes, sizeof yes);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    std::perror("bind");
    return 1;
  }
  ip_mreq join{};
  if (inet_pton(AF_INET, group.c_str(), &join.imr_multiaddr) != 1 ||
      inet_pton(AF_INET, iface.c_str(), &join.imr_interface) != 1) {
    std::fprintf(stderr, "not an IPv4 address: %s or %s\n", group.c_str(), iface.c_str());
    return 2;
  }
  if (setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join) != 0) {
    std::perror("joining the multicast group");
    return 1;
  }

  vigil::tracked::TrackerWrapperPacket packet;
  char buf[65536];
  for (long printed = 0; count < 0 || printed < count;) {
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n < 0) {
      std::perror("recv");
      return 1;
    }
    if (!packet.ParseFromArray(buf, static_cast<int>(n)) || !packet.has_tracked_frame()) continue;  // not a frame
    // source_name and uuid tell trackers on one group apart.
    if (!only_source.empty() && packet.source_name() != only_source) continue;
    const auto& f = packet.tracked_frame();
    int yellow = 0, blue = 0;
    for (const auto& r : f.robots()) (r.robot_id().team() == vigil::tracked::YELLOW ? yellow : blue)++;
    std::printf("frame %u t=%.4f source=%s", f.frame_number(), f.timestamp(), packet.source_name().c_str());
    if (f.balls_size() > 0) {
      const auto& b = f.balls(0);
      std::printf(" ball=%.3f,%.3f,%.3f", b.pos().x(), b.pos().y(), b.pos().z());
      if (b.has_vel()) std::printf(" vel=%.2f,%.2f,%.2f", b.vel().x(), b.vel().y(), b.vel().z());
    } else {
      std::printf(" ball=none");
    }
    std::printf(" robots=%d yellow,%d blue\n", yellow, blue);
    std::fflush(stdout);
    ++printed;
  }
  close(fd);
  return 0;
}
