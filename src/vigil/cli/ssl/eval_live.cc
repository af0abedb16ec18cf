#include "vigil/cli/ssl/eval_live.h"

#include "vigil/cli/child_process.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/core/output_file.h"
#include "vigil/ssl/eval/live_eval.h"
#include "vigil/ssl/pipeline/log_replay.h"
#include "vigil/ssl/pipeline/vision_decoder.h"
#include "vigil/ssl/sources/log/log_format.h"
#include "vigil/ssl/sources/log/log_reader.h"
#include "vigil/ssl/sources/log/log_writer.h"
#include "vigil/ssl/sources/net/udp_multicast.h"
#include "vigil/ssl/sources/tracked/tracked_frame_decoder.h"

#include "ssl_vision_wrapper.pb.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <iostream>
#include <optional>
#include <random>
#include <thread>

#include <unistd.h>

namespace vigil::cli {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

double wall_now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// A vision packet to play: when (seconds after the first) and its bytes.
struct PlayItem {
  double at_s = 0.0;
  double t_capture_s = 0.0;
  std::string payload;
};

struct Capture {
  std::vector<PlayItem> items;
  GroundTruth truth;
  std::size_t skipped_records = 0;  // not SSL_VISION_2014 (serve reads only those)
  std::optional<std::string> problem;  // the log broke off here; what came before is played
};

/// Reads the capture, cuts it to duration_s, and applies the added drift
/// and jitter: t_capture (and t_sent, and the truth's times) are squeezed
/// by (1 - drift) around the first capture, so vision's clock runs slow by
/// that much against the send times; each packet is sent later by an
/// exponential delay, never before the one ahead of it.
Capture load_capture(const LiveEvalArgs& a) {
  Capture c;
  c.truth = read_ground_truth(a.capture + ".sim_ball.csv", "");
  log::LogReader reader(a.capture + ".log");
  log::LogRecord rec;
  SSL_WrapperPacket packet;
  std::mt19937_64 rng(a.seed);
  std::exponential_distribution<double> jitter(a.jitter_ms > 0 ? 1e3 / a.jitter_ms : 1.0);
  double first_receive = NAN, first_capture = NAN, last_at = 0.0;
  const double squeeze = 1.0 - a.drift;
  while (reader.next(rec)) {
    if (rec.type != static_cast<std::int32_t>(log::MessageType::kVision2014)) {
      ++c.skipped_records;
      continue;
    }
    if (!packet.ParseFromString(rec.payload)) {
      ++c.skipped_records;
      continue;
    }
    const double receive = ns_to_s(rec.receive_time_ns);
    if (std::isnan(first_receive)) first_receive = receive;
    const double at = receive - first_receive;
    if (a.duration_s > 0 && at > a.duration_s) break;
    PlayItem item;
    item.t_capture_s = NAN;
    if (packet.has_detection()) {
      auto* d = packet.mutable_detection();
      if (std::isnan(first_capture)) first_capture = d->t_capture();
      d->set_t_capture(first_capture + (d->t_capture() - first_capture) * squeeze);
      d->set_t_sent(first_capture + (d->t_sent() - first_capture) * squeeze);
      item.t_capture_s = d->t_capture();
    }
    item.at_s = std::max(last_at, at + (a.jitter_ms > 0 ? jitter(rng) : 0.0));
    last_at = item.at_s;
    packet.SerializeToString(&item.payload);
    c.items.push_back(std::move(item));
  }
  if (reader.problem()) c.problem = reader.problem()->message;
  if (a.drift != 0.0 && !std::isnan(first_capture))
    for (BallTruth& b : c.truth.balls) {
      b.t_s = first_capture + (b.t_s - first_capture) * squeeze;
      b.v_m_s /= squeeze;
    }
  return c;
}

PublishedFrame to_published(double receive_s, const WorldState& w) {
  PublishedFrame f;
  f.receive_s = receive_s;
  f.t_s = w.t_s;
  if (!w.balls.empty()) {
    f.has_ball = true;
    f.ball_p_m = w.balls.front().p_F_m;
    f.ball_v_m_s = w.balls.front().v_F_m_s;
  }
  return f;
}

/// The floor of any live publisher: the same tracker given, for each
/// published frame, exactly the packets sent before that frame was
/// received, and predicted to the oracle clock's time of its receipt. What
/// live loses beyond this is serve's doing (its clock model, its
/// scheduling); what this loses against replay is the time between a
/// capture and the frames published after it, which replay never scores.
std::vector<PublishedFrame> floor_frames(const Capture& c, const std::vector<double>& send_s,
                                         const std::vector<PublishedFrame>& published, OracleClock& oracle,
                                         const std::string& config) {
  Tracker tracker(tracker_options_from(config));
  VisionDecoder decoder;
  std::vector<PublishedFrame> out;
  WorldState world;
  std::size_t next = 0;
  for (const PublishedFrame& f : published) {
    for (; next < c.items.size() && send_s[next] <= f.receive_s; ++next) {
      if (!decoder.decode(4, c.items[next].payload, static_cast<TimeNs>(std::llround(send_s[next] * 1e9)))) continue;
      if (decoder.has_geometry()) tracker.set_geometry(decoder.geometry());
      if (decoder.has_frame()) tracker.add_frame(decoder.frame());
    }
    if (next == 0) continue;
    tracker.flush();
    tracker.state_at(oracle.at(f.receive_s), world);
    out.push_back(to_published(f.receive_s, world));
  }
  return out;
}

/// Replay of the same packets, scored the same way: one state per detection frame.
std::vector<PublishedFrame> replay_frames(const Capture& c, const std::string& config, const fs::path& work) {
  const std::string log_path = (work / "played.log").string();
  {
    log::LogWriter writer(log_path);
    for (const PlayItem& item : c.items)
      writer.write(static_cast<TimeNs>(std::llround(item.at_s * 1e9)), log::MessageType::kVision2014, item.payload);
    writer.close();
  }
  Tracker tracker(tracker_options_from(config));
  std::vector<PublishedFrame> frames;
  LogReplayCallbacks cb;
  cb.on_output = [&](const OutputTag&, const WorldState& w) { frames.push_back(to_published(w.t_s, w)); };
  replay_log(log_path, tracker, cb);
  return frames;
}

std::string mm(const ErrorStats& s) {
  return fmt::format("{:8.1f} {:8.1f} {:8.1f} {:8.1f}", 1e3 * s.rmse, 1e3 * s.median, 1e3 * s.p95, 1e3 * s.max);
}

nlohmann::json stats_json(const ErrorStats& s, double scale) {
  return {{"n", s.n}, {"rmse", s.rmse * scale}, {"mean", s.mean * scale}, {"median", s.median * scale}, {"p95", s.p95 * scale},
          {"max", s.max * scale}};
}

}  // namespace

int run_eval_live(const LiveEvalArgs& a) {
  Capture capture;
  try {
    capture = load_capture(a);
  } catch (const std::exception& e) {
    std::cerr << "vigil eval --live: " << e.what() << "\n";
    return 1;
  }
  if (capture.items.empty()) {
    std::cerr << "vigil eval --live: " << a.capture << ".log holds no SSL_VISION_2014 packets\n";
    return 1;
  }
  const fs::path work = fs::temp_directory_path() / fmt::format("vigil_eval_live_{}", ::getpid());
  fs::create_directories(work);
  struct RemoveWork {
    fs::path p;
    ~RemoveWork() {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  } remove_work{work};

  // Addresses of our own on loopback (every 127/8 address is local).
  const unsigned pid = static_cast<unsigned>(::getpid());
  const std::string host = fmt::format("127.{}.{}.{}", 60 + (pid >> 16) % 60, (pid >> 8) & 0xffu, pid & 0xffu);
  const std::string vision = host + ":10006", tracked = host + ":10010";
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  const double span_s = capture.items.back().at_s;
  std::vector<std::string> serve_args = {self.string(), "serve", "--vision", vision, "--tracked", tracked,
                                         "--rate", fmt::format("{}", a.rate_hz), "--duration",
                                         fmt::format("{:.1f}", span_s + 10.0)};
  if (!a.config.empty()) serve_args.insert(serve_args.end(), {"--config", a.config});

  std::vector<PublishedFrame> published;
  TrackedFrameCounters tracked_counters;
  std::atomic<bool> stop{false};
  std::unique_ptr<net::UdpReceiver> receiver;
  try {
    receiver = std::make_unique<net::UdpReceiver>(net::ReceiverOptions{.endpoint = net::parse_endpoint(tracked)});
  } catch (const std::exception& e) {
    std::cerr << "vigil eval --live: " << e.what() << "\n";
    return 1;
  }
  std::thread listen([&] {
    net::Datagram dg;
    DecodedTrackedFrame frame;
    while (!stop.load()) {
      if (!receiver->receive(dg, milliseconds(50))) continue;
      if (decode_tracked_frame(dg.payload, frame, tracked_counters))
        published.push_back(to_published(ns_to_s(dg.receive_time_ns), frame.world));
    }
  });
  struct JoinListener {
    std::atomic<bool>& stop;
    std::thread& t;
    ~JoinListener() {
      stop = true;
      if (t.joinable()) t.join();
    }
  } join_listener{stop, listen};

  std::unique_ptr<ChildProcess> serve;
  try {
    serve = std::make_unique<ChildProcess>(serve_args, ChildOutput::kCapture);
  } catch (const std::exception& e) {
    std::cerr << "vigil eval --live: " << e.what() << "\n";
    return 1;
  }
  if (!serve->wait_for_output("vigil serve: vision", milliseconds(10000))) {
    std::cerr << "vigil eval --live: vigil serve did not start:\n" << serve->output();
    return 1;
  }
  std::cerr << fmt::format("vigil eval --live: playing {:.1f} s of {} in real time into vigil serve --rate {}{}{}\n",
                           span_s, a.capture, a.rate_hz,
                           a.drift != 0 ? fmt::format(", vision clock {:+.2f} % slow", 100 * a.drift) : "",
                           a.jitter_ms > 0 ? fmt::format(", {} ms mean jitter", a.jitter_ms) : "");

  // Play in real time, on the same clock the receiver stamps with.
  net::UdpSender sender(net::SenderOptions{.endpoint = net::parse_endpoint(vision)});
  std::vector<SentPacket> sent;
  std::vector<double> send_times;  // of every item
  sent.reserve(capture.items.size());
  send_times.reserve(capture.items.size());
  const double start_s = wall_now_s() + 0.2;
  for (const PlayItem& item : capture.items) {
    const double due = start_s + item.at_s;
    for (double now = wall_now_s(); now < due; now = wall_now_s())
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(due - now, 0.01)));
    const double send_s = wall_now_s();
    sender.send(item.payload);
    send_times.push_back(send_s);
    if (std::isfinite(item.t_capture_s)) sent.push_back({send_s, item.t_capture_s});
  }
  // Frames published after the last packet predict a ball no longer seen
  // (the capture's end, or the cut of --duration): not scored.
  const double last_send_s = send_times.back();
  std::this_thread::sleep_for(milliseconds(100));
  serve->signal(SIGINT);
  const int status = serve->wait(milliseconds(10000));
  stop = true;
  listen.join();
  if (status != 0) {
    std::cerr << "vigil eval --live: vigil serve failed:\n" << serve->output();
    return 1;
  }

  std::erase_if(published, [&](const PublishedFrame& f) { return f.receive_s > last_send_s + 0.02; });
  const LiveEvalReport live = score_live(capture.truth, sent, published);
  const std::vector<PublishedFrame> replayed = replay_frames(capture, a.config, work);
  const BallErrors replay = score_ball_errors(capture.truth, replayed);
  // Replay "receives" each packet at its capture time, and its output for
  // a packet comes right after.
  std::vector<SentPacket> captured;
  for (const SentPacket& p : sent) captured.push_back({p.t_capture_s - 1e-6, p.t_capture_s});
  std::sort(captured.begin(), captured.end(), [](const SentPacket& x, const SentPacket& y) { return x.send_s < y.send_s; });
  const KickLags replay_kicks = score_kicks(capture.truth, captured, replayed);
  OracleClock oracle(sent);
  const LiveEvalReport floor = score_live(capture.truth, sent, floor_frames(capture, send_times, published, oracle, a.config));
  auto ratio = [](double x, double y) { return y > 0 ? x / y : NAN; };
  auto kicks_text = [](const KickLags& k) {
    return fmt::format("{} kicks, shown in frame {:.0f} (median; 0: the first after the first sighting), {:.0f} at "
                       "most, {:.1f} ms after it (median), {:.1f} ms at most; {} never shown",
                       k.kicks, k.frames.median, k.frames.max, 1e3 * k.s.median, 1e3 * k.s.max, k.never_shown);
  };

  std::cout << fmt::format("live evaluation of {} ({:.1f} s, {} packets sent; {} tracked frames received)\n",
                           a.capture, span_s, sent.size(), live.frames)
            << "ball error, mm                  rmse   median      p95      max   (placements left out)\n"
            << fmt::format("  live (serve)              {}   {} frames scored, {} without a ball\n",
                           mm(live.ball_physical_m), live.frames_scored, live.frames_no_ball)
            << fmt::format("  live, kicks seen          {}   {} frames stamped after a kick but sent before "
                           "its first sighting left out\n",
                           mm(live.ball_observable_m), live.frames_before_sighting)
            << fmt::format("  perfect clock             {}   the same tracker, packets and moments, on the "
                           "oracle's clock\n",
                           mm(floor.ball_physical_m))
            << fmt::format("  perfect clock, kicks seen {}\n", mm(floor.ball_observable_m))
            << fmt::format("  replay                    {}   at capture times only\n", mm(replay.physical_m))
            << fmt::format("  live / replay             {:8.2f} {:8.2f} {:8.2f} {:8.2f}\n",
                           ratio(live.ball_physical_m.rmse, replay.physical_m.rmse),
                           ratio(live.ball_physical_m.median, replay.physical_m.median),
                           ratio(live.ball_physical_m.p95, replay.physical_m.p95),
                           ratio(live.ball_physical_m.max, replay.physical_m.max))
            << fmt::format("  live, kicks seen / replay {:8.2f} {:8.2f} {:8.2f} {:8.2f}\n",
                           ratio(live.ball_observable_m.rmse, replay.physical_m.rmse),
                           ratio(live.ball_observable_m.median, replay.physical_m.median),
                           ratio(live.ball_observable_m.p95, replay.physical_m.p95),
                           ratio(live.ball_observable_m.max, replay.physical_m.max))
            << fmt::format("  live, every frame         {}\n", mm(live.ball_m))
            << fmt::format("timestamps: {}\n",
                           live.timestamps_not_increasing == 0
                               ? std::string("strictly increasing")
                               : fmt::format("{} did not increase (largest step back {:.1f} ms)",
                                             live.timestamps_not_increasing, 1e3 * live.largest_step_back_s))
            << fmt::format("vision clock: {:+.3f} % slow against ours (oracle); |timestamp - oracle| median {:.1f} "
                           "ms, p95 {:.1f} ms, max {:.1f} ms\n",
                           100 * live.oracle_drift, 1e3 * live.clock_error_s.median, 1e3 * live.clock_error_s.p95,
                           1e3 * live.clock_error_s.max)
            << fmt::format("predicted past the newest data: median {:.1f} ms, p95 {:.1f} ms (the oracle's: {:.1f} ms, "
                           "{:.1f} ms)\n",
                           1e3 * live.horizon_s.median, 1e3 * live.horizon_s.p95, 1e3 * live.true_horizon_s.median,
                           1e3 * live.true_horizon_s.p95)
            << "kicks, live:   " << kicks_text(live.kicks) << "\n"
            << "kicks, replay: " << kicks_text(replay_kicks) << "\n";
  if (tracked_counters.undecodable > 0)
    std::cout << tracked_counters.undecodable << " received datagrams were not tracked frames\n";
  if (capture.skipped_records > 0)
    std::cout << capture.skipped_records << " log records were not SSL_VISION_2014 packets (serve reads only those): "
              << "not played\n";

  if (!a.series.empty()) {
    std::ostringstream s;
    s << "t_s,ball_error_m\n" << std::fixed << std::setprecision(6);
    for (const auto& [t, e] : live.ball_series) s << t << "," << e << "\n";
    write_text_file(a.series, s.str());
  }
  if (!a.json.empty()) {
    nlohmann::json j = {
        {"capture", a.capture},
        {"duration_s", span_s},
        {"added_drift", a.drift},
        {"added_jitter_ms", a.jitter_ms},
        {"rate_hz", a.rate_hz},
        {"packets_sent", sent.size()},
        {"frames_received", live.frames},
        {"frames_scored", live.frames_scored},
        {"frames_no_ball", live.frames_no_ball},
        {"live_ball_mm", stats_json(live.ball_physical_m, 1e3)},
        {"live_ball_all_mm", stats_json(live.ball_m, 1e3)},
        {"replay_ball_mm", stats_json(replay.physical_m, 1e3)},
        {"perfect_clock_ball_mm", stats_json(floor.ball_physical_m, 1e3)},
        {"perfect_clock_ball_kicks_seen_mm", stats_json(floor.ball_observable_m, 1e3)},
        {"rmse_ratio", ratio(live.ball_physical_m.rmse, replay.physical_m.rmse)},
        {"p95_ratio", ratio(live.ball_physical_m.p95, replay.physical_m.p95)},
        {"timestamps_not_increasing", live.timestamps_not_increasing},
        {"largest_step_back_ms", 1e3 * live.largest_step_back_s},
        {"oracle_drift", live.oracle_drift},
        {"clock_error_ms", stats_json(live.clock_error_s, 1e3)},
        {"horizon_ms", stats_json(live.horizon_s, 1e3)},
        {"oracle_horizon_ms", stats_json(live.true_horizon_s, 1e3)},
        {"live_ball_kicks_seen_mm", stats_json(live.ball_observable_m, 1e3)},
        {"frames_before_sighting", live.frames_before_sighting},
        {"kicks", live.kicks.kicks},
        {"kicks_never_shown", live.kicks.never_shown},
        {"kick_lag_frames", stats_json(live.kicks.frames, 1.0)},
        {"kick_lag_ms", stats_json(live.kicks.s, 1e3)},
        {"replay_kick_lag_frames", stats_json(replay_kicks.frames, 1.0)},
    };
    write_text_file(a.json, j.dump(2) + "\n");
  }
  if (capture.problem) {
    std::cerr << "vigil eval --live: " << a.capture << ".log: " << *capture.problem
              << " (everything before it was played and scored)\n";
    return 1;
  }
  return 0;
}

}  // namespace vigil::cli
