// vigil serve --vision ADDR:PORT --tracked ADDR:PORT [--iface IF] [--rate HZ]
// Live tracking: vision packets in, tracked frames out at a fixed rate, each
// predicted to the moment it is sent.
//
// Clocks: the tracker runs on the vision clock (t_capture). The moment a
// frame is sent is mapped onto that clock by a model of the vision clock's
// offset and drift against ours (ssl/pipeline/clock_model.h: the lower
// envelope of receive - t_capture), so a frame predicted "to now" makes up
// for vision's latency without running ahead of it when vision's clock
// runs slow, as simulators' do. Published timestamps strictly increase.
// This is the only place in vigil that reads a wall clock.
#include "vigil/cli/command_registry.h"
#include "vigil/cli/stop_signal.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/ssl/pipeline/clock_model.h"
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
  double status_s = 10.0;   // a status line this often (0: none)
  bool quiet = false;
  std::string http;  // the live view's ADDR:PORT; empty: no view
};

TimeNs wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string clock_text(const ClockStatus& c, double horizon_s) {
  if (!c.ready) return "vision clock not yet seen";
  return fmt::format("vision clock {:.3f} s behind ours, {:+.3f} % drift, latency {:.1f} ms above the fastest packets, "
                     "predicted {:.1f} ms past the newest detection{}",
                     c.offset_s, 100.0 * c.drift, 1e3 * c.latency_s, 1e3 * horizon_s,
                     c.steps ? fmt::format(", {} clock steps", c.steps) : std::string());
}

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
  ClockModel clock;
  double newest_capture_s = -std::numeric_limits<double>::infinity();
  double last_published_s = -std::numeric_limits<double>::infinity();
  double horizon_s = 0.0;
  std::size_t clock_steps_seen = 0;
  double last_capture_s = -std::numeric_limits<double>::infinity();
  const TrackedFrameSource source{make_uuid(), a.name};
  vigil::tracked::TrackerWrapperPacket packet;
  WorldState world;
  std::string bytes;
  net::Datagram dg;
  std::uint32_t frame_number = 0;
  std::map<int, std::uint64_t> camera_packets;  // for the status line
  std::int64_t step_ns = 0, steps_timed = 0;     // the tracker's time per packet, for the page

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
  const auto status_period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(a.status_s > 0 ? a.status_s : 1e9));
  auto next_status = start + status_period;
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
          const CameraFrame& frame = decoder.frame();
          const auto t0 = std::chrono::steady_clock::now();
          tracker.add_frame(frame);
          step_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
          ++steps_timed;
          ++camera_packets[frame.camera_id];
          if (view) last_frames[frame.camera_id] = frame;
          if (clock.observe(ns_to_s(dg.receive_time_ns), frame.t_capture_s)) {
            newest_capture_s = std::max(newest_capture_s, frame.t_capture_s);
            last_capture_s = frame.t_capture_s;
          }
        }
      }
      continue;
    }
    next_publish += period;
    if (now - next_publish > 10 * period) next_publish = now + period;  // fell behind: do not burst
    if (!clock.ready()) continue;
    // What has come is used now: a camera of the same instant that is still
    // on its way is folded in exactly when it comes (the tracker rewinds).
    if (tracker.has_pending()) tracker.flush();
    // Vision's clock jumped (a restarted SSL-Vision or simulator): the
    // frames follow it, back too; between steps they strictly increase.
    if (const std::size_t steps = clock.status().steps; steps != clock_steps_seen) {
      clock_steps_seen = steps;
      last_published_s = -std::numeric_limits<double>::infinity();
      newest_capture_s = last_capture_s;
    }
    const double t_s = std::max(clock.to_capture(ns_to_s(wall_now_ns())), std::nextafter(last_published_s, INFINITY));
    last_published_s = t_s;
    horizon_s = t_s - newest_capture_s;
    tracker.state_at(t_s, world);
    encode_tracked_frame(world, frame_number++, source, packet);
    packet.SerializeToString(&bytes);
    sender.send(bytes);
    if (view && now >= next_view && view->has_viewers()) {
      next_view = now + view_period;
      view_source.packets = receiver.counters().datagrams;
      view_source.undecodable = receiver.counters().undecodable;
      const ClockStatus c = clock.status();
      view_source.clock_known = c.ready;
      view_source.clock_drift = c.drift;
      view_source.clock_latency_s = c.latency_s;
      view_source.horizon_s = horizon_s;
      view::TrackerView mind = view::tracker_view(tracker, t_s);
      if (steps_timed > 0) mind.step_us = 1e-3 * static_cast<double>(step_ns) / static_cast<double>(steps_timed);
      view->publish(view::view_state_json(world, tracker.geometry(), last_frames, view_source, &mind));
    }
    if (!a.quiet && now >= next_status) {
      next_status = now + status_period;
      std::string cameras;
      for (const auto& [id, n] : camera_packets) cameras += fmt::format("{}{}: {}", cameras.empty() ? "" : ", ", id, n);
      const auto& c = receiver.counters();
      std::cerr << fmt::format("vigil serve: {:.0f} s: packets per camera {}; {} undecodable, {} dropped; {} ball hypotheses "
                               "and {} robots tracked; {} frames sent; {}\n",
                               std::chrono::duration<double>(now - start).count(),
                               cameras.empty() ? std::string("(none yet)") : cameras, c.undecodable, c.dropped,
                               world.balls.size(), world.robots.size(), sender.sent(),
                               clock_text(clock.status(), horizon_s));
    }
  }
  tracker.flush();
  if (!a.quiet) {
    const auto& c = receiver.counters();
    std::cerr << fmt::format("vigil serve: {} datagrams ({} undecodable, {} oversized, {} dropped); {} tracked "
                             "frames sent, {} failed\n",
                             c.datagrams, c.undecodable, c.oversized, c.dropped, sender.sent(), sender.failed())
              << "vigil serve: " << clock_text(clock.status(), horizon_s) << "\n"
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
  cmd->add_option("--status", args->status_s, "print a status line this often, s (0: never)")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_flag("--quiet", args->quiet, "no startup line, status lines or summary");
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
