#include "vigil/cli/ssl/replay_view.h"

#include "vigil/cli/stop_signal.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/ssl/pipeline/log_replay.h"
#include "vigil/ssl/view/view_page.h"
#include "vigil/ssl/view/view_server.h"
#include "vigil/ssl/view/view_state.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <chrono>
#include <csignal>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>

namespace vigil::cli {
namespace {

using Clock = std::chrono::steady_clock;

/// What the page asks for; written by the server's thread, read by the loop.
struct Controls {
  std::mutex mutex;
  bool paused = false;
  int steps = 0;       // frames to advance while paused
  double speed = 1.0;  // times real time; 0: as fast as the machine goes
  double seek_s = -1;  // a capture time to jump to, or < 0
  std::uint64_t bad = 0;

  void apply(const std::string& text) {
    const nlohmann::json m = nlohmann::json::parse(text, nullptr, false);
    std::lock_guard lock(mutex);
    if (!m.is_object() || !m.contains("cmd") || !m["cmd"].is_string()) {
      ++bad;
      return;
    }
    const std::string cmd = m["cmd"];
    auto number = [&](const char* key, double& out) {
      if (m.contains(key) && m[key].is_number() && std::isfinite(m[key].get<double>())) {
        out = m[key].get<double>();
        return true;
      }
      ++bad;
      return false;
    };
    if (cmd == "pause") {
      paused = true;
    } else if (cmd == "play") {
      paused = false;
    } else if (cmd == "step") {
      paused = true;
      ++steps;
    } else if (cmd == "speed") {
      double v = 1.0;
      if (number("value", v) && v >= 0.0 && v <= 1000.0) speed = v;
    } else if (cmd == "seek") {
      number("t", seek_s);
    } else {
      ++bad;
    }
  }
};

}  // namespace

int run_replay_view(const ReplayViewArgs& a) {
  const VisionInputs loaded = load_vision_inputs(a.in);
  const std::vector<VisionInput>& inputs = loaded.inputs;
  std::size_t n_frames = 0;
  double t_from = 0, t_to = 0;
  for (const VisionInput& in : inputs) {
    if (!in.frame) continue;
    if (n_frames++ == 0) t_from = in.frame->t_capture_s;
    t_from = std::min(t_from, in.frame->t_capture_s);
    t_to = std::max(t_to, in.frame->t_capture_s);
  }
  if (n_frames == 0) {
    std::cerr << "vigil replay: " << a.in << " holds no detection packets to view\n";
    return 1;
  }
  if (loaded.read.problem)
    std::cerr << fmt::format("vigil replay: {}: byte {}: {} (viewing everything before it)\n", a.in,
                             loaded.read.problem->offset, loaded.read.problem->message);

  view::ViewServer server({.address = a.http, .page = std::string(view::view_page())});
  Controls controls;
  controls.speed = a.speed;
  server.on_message([&controls](const std::string& m) { controls.apply(m); });
  stop_on_signals();
  std::cerr << fmt::format("vigil replay: {} ({} camera packets, {:.1f} s) in the live view at {} (Ctrl-C ends)\n",
                           a.in, n_frames, t_to - t_from, server.url());

  const TrackerOptions options = tracker_options_from(a.config);
  auto tracker = std::make_unique<Tracker>(options);
  std::map<int, CameraFrame> last_frames;
  std::size_t next = 0;  // the next input to feed
  double t_now = t_from;
  // Playback clock: input time t is due at wall_start + (t - t_start) / speed.
  Clock::time_point wall_start = Clock::now();
  double t_start = t_from, speed = a.speed;
  Clock::time_point next_view = Clock::now();
  view::ViewSource source;
  source.mode = "replay";
  source.t_from_s = t_from;
  source.t_to_s = t_to;
  WorldState world;
  std::int64_t step_ns = 0, steps_timed = 0;  // the tracker's time per packet, for the page

  auto feed = [&](const VisionInput& in) {
    if (in.geometry) tracker->set_geometry(*in.geometry);
    if (in.frame) {
      const auto t0 = Clock::now();
      tracker->add_frame(*in.frame);
      step_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
      ++steps_timed;
      last_frames[in.frame->camera_id] = *in.frame;
      t_now = std::max(t_now, in.frame->t_capture_s);  // cameras' packets come a little out of order
      ++source.packets;
    }
  };
  while (!stop_requested()) {
    bool paused = false;
    int steps = 0;
    double seek = -1;
    {
      std::lock_guard lock(controls.mutex);
      paused = controls.paused;
      steps = std::exchange(controls.steps, 0);
      seek = std::exchange(controls.seek_s, -1);
      if (controls.speed != speed) {  // keep the position, change the pace
        speed = controls.speed;
        wall_start = Clock::now();
        t_start = t_now;
      }
    }
    if (seek >= 0) {
      // The tracker is causal: its state at t is that of a run from the start.
      tracker = std::make_unique<Tracker>(options);
      last_frames.clear();
      source.packets = 0;
      next = 0;
      t_now = t_from;
      while (next < inputs.size() && (!inputs[next].frame || inputs[next].frame->t_capture_s <= seek)) feed(inputs[next++]);
      wall_start = Clock::now();
      t_start = t_now;
      next_view = Clock::now();
    }
    const bool at_end = next >= inputs.size();
    if (paused || at_end) {
      for (; steps > 0 && next < inputs.size(); --steps) {
        while (next < inputs.size() && !inputs[next].frame) feed(inputs[next++]);
        if (next < inputs.size()) feed(inputs[next++]);
      }
      wall_start = Clock::now();
      t_start = t_now;
    } else {
      // Feed what is due by now (all of it at speed 0, up to the next view).
      const auto now = Clock::now();
      const double due_t = speed > 0 ? t_start + std::chrono::duration<double>(now - wall_start).count() * speed
                                     : std::numeric_limits<double>::infinity();
      while (next < inputs.size() && (!inputs[next].frame || inputs[next].frame->t_capture_s <= due_t)) {
        feed(inputs[next++]);
        if (speed == 0 && Clock::now() >= next_view) break;
      }
    }
    const auto now = Clock::now();
    if (now >= next_view) {
      next_view = now + std::chrono::milliseconds(paused || at_end ? 250 : 16);
      if (server.has_viewers()) {
        tracker->state_at(t_now, world);
        source.paused = paused || at_end;
        source.speed = speed;
        view::TrackerView mind = view::tracker_view(*tracker, t_now);
        if (steps_timed > 0) mind.step_us = 1e-3 * static_cast<double>(step_ns) / static_cast<double>(steps_timed);
        server.publish(view::view_state_json(world, tracker->geometry(), last_frames, source, &mind));
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(speed == 0 && !paused ? 0 : 2));
  }
  const view::ViewCounters v = server.counters();
  std::cerr << fmt::format("live view: {} viewers, {} states sent, {} requests for nothing there, {} messages from "
                           "pages ({} not understood)\n",
                           v.viewers_total, v.sent, v.not_found, v.messages_in, controls.bad);
  return 0;
}

}  // namespace vigil::cli
