// vigil serve --vision ADDR:PORT --tracked ADDR:PORT [--iface IF] [--rate HZ]
// Live tracking: vision packets in, tracked frames out at a fixed rate, each
// predicted to the moment it is sent.
//
// Clocks: the tracker runs on the vision clock (t_capture). The moment a
// frame is sent is mapped onto that clock by the smallest recent offset
// between our receive time and t_capture (the clock offset plus the
// minimum latency), so a frame predicted "to now" compensates the latency
// of vision. This is the only place in vigil that reads a wall clock.
#include "vigil/cli/command_registry.h"
#include "vigil/cli/ssl/stop_signal.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/ssl/pipeline/vision_decoder.h"
#include "vigil/ssl/sinks/tracked_frame_encoder.h"
#include "vigil/ssl/sources/net/udp_multicast.h"
#include "vigil/ssl/view/view_page.h"
#include "vigil/ssl/view/view_server.h"
#include "vigil/ssl/view/view_state.h"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <memory>

namespace vigil::cli {
namespace {

struct ServeArgs {
  std::string vision = "224.5.23.2:10006", tracked = "224.5.23.2:10010", iface, config, name = "vigil";
  double rate_hz = 100.0;
  double duration_s = 0.0;  // 0: until SIGINT/SIGTERM
  bool quiet = false;
  std::string http;  // the live view's ADDR:PORT; empty: no view
};

TimeNs wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Smallest (receive - t_capture) over a sliding window of packets: the clock
// offset between vision and us, plus vision's minimum latency.
class ClockMap {
 public:
  void observe(double receive_s, double t_capture_s) {
    const double offset = receive_s - t_capture_s;
    if (offset < window_min_) window_min_ = offset;
    if (++n_ >= kWindow) {  // restart the window so a clock change is followed
      current_ = window_min_;
      window_min_ = std::numeric_limits<double>::infinity();
      n_ = 0;
    }
    if (!std::isfinite(current_)) current_ = offset;
    current_ = std::min(current_, offset);
  }
  bool ready() const { return std::isfinite(current_); }
  double vision_time(double wall_s) const { return wall_s - current_; }

 private:
  static constexpr int kWindow = 600;
  double current_ = std::numeric_limits<double>::infinity();
  double window_min_ = std::numeric_limits<double>::infinity();
  int n_ = 0;
};

int run_serve(const ServeArgs& a) {
  Tracker tracker(tracker_options_from(a.config));
  net::ReceiverOptions ro;
  ro.endpoint = net::parse_endpoint(a.vision);
  ro.interface = a.iface;
  net::UdpReceiver receiver(ro);
  net::SenderOptions so;
  so.endpoint = net::parse_endpoint(a.tracked);
  so.interface = a.iface;
  net::UdpSender sender(so);

  stop_on_signals();
  VisionDecoder decoder;
  ClockMap clock;
  const TrackedFrameSource source{make_uuid(), a.name};
  vigil::tracked::TrackerWrapperPacket packet;
  WorldState world;
  std::string bytes;
  net::Datagram dg;
  std::uint32_t frame_number = 0;
  double pending_since_s = 0.0;

  // The live view: its own threads send to browsers; this loop only hands
  // it a state at most 60 times a second, and only while someone watches.
  std::unique_ptr<view::ViewServer> view;
  std::map<int, CameraFrame> last_frames;  // each camera's newest, for the view
  view::ViewSource view_source;
  view_source.mode = "live";
  view_source.rate_hz = a.rate_hz;
  if (!a.http.empty()) {
    view = std::make_unique<view::ViewServer>(view::ViewServerOptions{.address = a.http, .page = std::string(view::view_page())});
    std::cerr << "vigil serve: live view at " << view->url() << "\n";
  }
  const auto view_period = std::chrono::milliseconds(1000 / 60);
  auto next_view = std::chrono::steady_clock::now();

  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / a.rate_hz));
  const auto start = std::chrono::steady_clock::now();
  auto next_publish = start + period;
  if (!a.quiet)
    std::cerr << fmt::format("vigil serve: vision {} -> tracked {} at {} Hz (uuid {})\n", a.vision, a.tracked,
                             a.rate_hz, source.uuid);
  while (!stop_requested()) {
    const auto now = std::chrono::steady_clock::now();
    if (a.duration_s > 0 && now - start > std::chrono::duration<double>(a.duration_s)) break;
    if (now < next_publish) {
      const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(next_publish - now);
      if (receiver.receive(dg, std::max(wait, std::chrono::milliseconds(0)))) {
        if (!decoder.decode(4, dg.payload, dg.receive_time_ns)) {
          receiver.count_undecodable();
          continue;
        }
        if (decoder.has_geometry()) tracker.set_geometry(decoder.geometry());
        if (decoder.has_frame()) {
          const bool was_pending = tracker.has_pending();
          tracker.add_frame(decoder.frame());
          if (view) last_frames[decoder.frame().camera_id] = decoder.frame();
          clock.observe(ns_to_s(dg.receive_time_ns), decoder.frame().t_capture_s);
          if (!was_pending && tracker.has_pending()) pending_since_s = ns_to_s(dg.receive_time_ns);
        }
      }
      continue;
    }
    next_publish += period;
    if (now - next_publish > 10 * period) next_publish = now + period;  // fell behind: do not burst
    if (!clock.ready()) continue;
    const double wall_s = ns_to_s(wall_now_ns());
    // Cameras that have not reported within 5 ms are not waited for.
    if (tracker.has_pending() && wall_s - pending_since_s > 0.005) tracker.flush();
    tracker.state_at(clock.vision_time(wall_s), world);
    encode_tracked_frame(world, frame_number++, source, packet);
    packet.SerializeToString(&bytes);
    sender.send(bytes);
    if (view && now >= next_view && view->has_viewers()) {
      next_view = now + view_period;
      view_source.packets = receiver.counters().datagrams;
      view_source.undecodable = receiver.counters().undecodable;
      view->publish(view::view_state_json(world, tracker.geometry(), last_frames, view_source));
    }
  }
  tracker.flush();
  if (!a.quiet) {
    const auto& c = receiver.counters();
    std::cerr << fmt::format("vigil serve: {} datagrams ({} undecodable, {} oversized, {} dropped); {} tracked "
                             "frames sent, {} failed\n",
                             c.datagrams, c.undecodable, c.oversized, c.dropped, sender.sent(), sender.failed())
              << tracker_summary(tracker);
    if (view) {
      const view::ViewCounters v = view->counters();
      std::cerr << fmt::format("live view: {} viewers ({} refused), {} states sent to them, {} requests for "
                               "nothing there, {} messages from pages\n",
                               v.viewers_total, v.viewers_refused, v.sent, v.not_found, v.messages_in);
    }
  }
  return 0;
}

void setup_serve(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* cmd = app.add_subcommand("serve", "Track live vision and publish tracked frames at a fixed rate");
  cmd->add_option("--vision", args->vision, "vision multicast group or address, ADDR:PORT")->capture_default_str();
  cmd->add_option("--tracked", args->tracked, "where to publish tracked frames, ADDR:PORT")->capture_default_str();
  cmd->add_option("--iface", args->iface, "network interface (name or IPv4), e.g. lo");
  cmd->add_option("--rate", args->rate_hz, "publishing rate, Hz")->check(CLI::Range(1.0, 1000.0))->capture_default_str();
  cmd->add_option("--duration", args->duration_s, "stop after this many seconds (0: at SIGINT/SIGTERM)");
  cmd->add_option("--name", args->name, "source_name in the published packets")->capture_default_str();
  cmd->add_option("--config", args->config, "tracker options, YAML")->check(CLI::ExistingFile);
  cmd->add_flag("--quiet", args->quiet, "no startup line or summary");
  CLI::Option* http = cmd->add_option("--http", args->http,
                  "serve the live view (a web page of the field, the detections and the tracker's state) at "
                  "ADDR:PORT; loopback unless you name another address")
      ->expected(0, 1)
      ->default_str("127.0.0.1:8080");
  cmd->callback([args, http] {
    if (http->count() > 0 && args->http.empty()) args->http = "127.0.0.1:8080";  // --http alone
    if (const int rc = run_serve(*args); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_serve);
}  // namespace vigil::cli
