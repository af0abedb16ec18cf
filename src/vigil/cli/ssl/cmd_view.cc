// vigil view --vision ADDR:PORT [--tracked ADDR:PORT] [--iface IF] [--http ADDR:PORT]
// The live view alone, for any SSL-Vision and any tracker that publishes
// tracked frames (vigil's or another's), as ssl-vision-client shows them:
// each camera's detections, and the tracker's world when --tracked is
// given. No tracking here: what the page shows is what arrives.
#include "vigil/cli/command_registry.h"
#include "vigil/cli/stop_signal.h"
#include "vigil/ssl/pipeline/vision_decoder.h"
#include "vigil/ssl/sources/net/udp_multicast.h"
#include "vigil/ssl/sources/tracked/tracked_frame_decoder.h"
#include "vigil/ssl/view/view_page.h"
#include "vigil/ssl/view/view_server.h"
#include "vigil/ssl/view/view_state.h"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

namespace vigil::cli {
namespace {

struct ViewArgs {
  std::string vision = "224.5.23.2:10006", tracked, iface, http = "127.0.0.1:8080";
  double duration_s = 0.0;
};

std::unique_ptr<net::UdpReceiver> receiver_for(const std::string& endpoint, const std::string& iface) {
  net::ReceiverOptions o;
  o.endpoint = net::parse_endpoint(endpoint);
  o.interface = iface;
  return std::make_unique<net::UdpReceiver>(o);
}

int run_view(const ViewArgs& a) {
  auto vision = receiver_for(a.vision, a.iface);
  std::unique_ptr<net::UdpReceiver> tracked;
  if (!a.tracked.empty()) tracked = receiver_for(a.tracked, a.iface);
  view::ViewServer server({.address = a.http, .page = std::string(view::view_page())});
  stop_on_signals();
  std::cerr << fmt::format("vigil view: vision {}{} in the live view at {}\n", a.vision,
                           tracked ? " and tracked frames " + a.tracked : "", server.url());

  VisionDecoder decoder;
  FieldGeometry geometry;
  std::map<int, CameraFrame> last_frames;
  DecodedTrackedFrame frame;
  TrackedFrameCounters tracked_counters;
  WorldState world;
  std::string source_name;
  view::ViewSource source;
  source.mode = "view";
  net::Datagram dg;
  const auto start = std::chrono::steady_clock::now();
  auto next_view = start;
  while (!stop_requested()) {
    const auto now = std::chrono::steady_clock::now();
    if (a.duration_s > 0 && now - start > std::chrono::duration<double>(a.duration_s)) break;
    // Both sockets in turn, a few milliseconds each at most.
    if (vision->receive(dg, std::chrono::milliseconds(tracked ? 2 : 5))) {
      if (!decoder.decode(4, dg.payload, dg.receive_time_ns)) {
        vision->count_undecodable();
      } else {
        if (decoder.has_geometry()) geometry = decoder.geometry();
        if (decoder.has_frame()) {
          last_frames[decoder.frame().camera_id] = decoder.frame();
          world.t_s = std::max(world.t_s, decoder.frame().t_capture_s);
        }
      }
    }
    if (tracked && tracked->receive(dg, std::chrono::milliseconds(2))) {
      if (decode_tracked_frame(dg.payload, frame, tracked_counters)) {
        world = frame.world;
        source_name = frame.source_name;
      } else {
        tracked->count_undecodable();
      }
    }
    if (std::chrono::steady_clock::now() >= next_view) {
      next_view = std::chrono::steady_clock::now() + std::chrono::milliseconds(16);
      if (server.has_viewers()) {
        source.packets = vision->counters().datagrams;
        source.undecodable = vision->counters().undecodable;
        source.tracker = source_name;
        server.publish(view::view_state_json(world, geometry, last_frames, source));
      }
    }
  }
  const view::ViewCounters v = server.counters();
  std::cerr << fmt::format("vigil view: {} vision datagrams ({} undecodable); {} tracked frames ({} undecodable, "
                           "{} balls or robots dropped); live view: {} viewers, {} states sent\n",
                           vision->counters().datagrams, vision->counters().undecodable, tracked_counters.packets,
                           tracked_counters.undecodable, tracked_counters.dropped, v.viewers_total, v.sent);
  return 0;
}

void setup_view(CLI::App& app) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view", "The live view alone: any SSL-Vision's detections and any tracker's tracked frames in a web page");
  cmd->add_option("--vision", args->vision, "vision multicast group or address, ADDR:PORT")->capture_default_str();
  cmd->add_option("--tracked", args->tracked, "tracked frames to show, ADDR:PORT (e.g. 224.5.23.2:10010)");
  cmd->add_option("--iface", args->iface, "network interface (name or IPv4), e.g. lo");
  cmd->add_option("--http", args->http, "the page's ADDR:PORT; loopback unless you name another address")
      ->capture_default_str();
  cmd->add_option("--duration", args->duration_s, "stop after this many seconds (0: at SIGINT/SIGTERM)");
  cmd->callback([args] {
    if (const int rc = run_view(*args); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_view);
}  // namespace vigil::cli
