// vigil eval: run the tracker on a log and score it against ground truth.
//   vigil eval --capture DIR/NAME        (NAME.log, NAME.sim_ball.csv, NAME.sim_robots.csv)
//   vigil eval LOG --truth-ball CSV [--truth-robots CSV]
//   vigil eval --scenario NAME [--seed N] [--duration S]   (simulated first, into --work)
//   vigil eval --live --capture DIR/NAME | --scenario NAME   (through vigil serve, in real time)
#include "vigil/cli/command_registry.h"
#include "vigil/cli/ssl/eval_live.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/core/output_file.h"
#include "vigil/ssl/eval/tracking_eval.h"
#include "vigil/ssl/pipeline/log_replay.h"
#include "vigil/ssl/pipeline/sim_capture.h"
#include "vigil/ssl/sim/ssl_scenario.h"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <unistd.h>

namespace vigil::cli {
namespace {

struct EvalArgs {
  std::string capture, log, truth_ball, truth_robots, json, series, config;
  std::string scenario, work;
  std::uint64_t seed = 1;
  double duration_s = 60.0;
  bool duration_given = false;
  bool live = false;
  LiveEvalArgs live_args;
};

int run_eval(EvalArgs a) {
  if (!a.scenario.empty()) {
    // A scenario is simulated into a capture first, exactly as `vigil sim`
    // writes it, so that what is scored is what a log replay would see.
    sim::ScenarioOptions o;
    try {
      o = sim::scenario(a.scenario, a.seed, a.duration_s);
    } catch (const std::invalid_argument& e) {  // an unknown scenario: misused
      std::cerr << "vigil eval: " << e.what() << "\n";
      return 2;
    }
    const std::filesystem::path work =
        a.work.empty() ? std::filesystem::temp_directory_path() / ("vigil_eval_" + std::to_string(::getpid()))
                       : std::filesystem::path(a.work);
    std::filesystem::create_directories(work);
    a.capture = (work / a.scenario).string();
    write_sim_capture(sim::run_scenario(o), a.capture + ".log", a.capture);
  }
  if (!a.capture.empty()) {
    a.log = a.capture + ".log";
    a.truth_ball = a.capture + ".sim_ball.csv";
    if (a.truth_robots.empty() && std::filesystem::exists(a.capture + ".sim_robots.csv"))
      a.truth_robots = a.capture + ".sim_robots.csv";
  }
  if (a.live) {
    if (a.capture.empty()) {
      std::cerr << "vigil eval --live: give --capture DIR/NAME or --scenario NAME\n";
      return 2;
    }
    LiveEvalArgs live = a.live_args;
    live.capture = a.capture;
    live.config = a.config;
    live.json = a.json;
    live.series = a.series;
    live.seed = a.seed;
    if (a.duration_given && a.scenario.empty()) live.duration_s = a.duration_s;
    return run_eval_live(live);
  }
  if (a.log.empty() || a.truth_ball.empty()) {
    std::cerr << "vigil eval: give --capture DIR/NAME, --scenario NAME, or a LOG with --truth-ball CSV\n";
    return 2;
  }
  const GroundTruth truth = read_ground_truth(a.truth_ball, a.truth_robots);
  Tracker tracker(tracker_options_from(a.config));
  TrackingEvaluator eval(truth);
  LogReplayCallbacks cb;
  cb.on_frame = [&](const CameraFrame& f) {
    for (const BallDetection& b : f.balls) eval.add_raw_ball(f.t_capture_s, b.p_F_m);
  };
  cb.on_output = [&](const OutputTag&, const WorldState& w) { eval.add(w); };
  const LogReplayResult r = replay_log(a.log, tracker, cb);
  const EvalReport report = eval.finish();
  std::cout << "eval " << a.log << " (" << truth.balls.size() << " ball truth rows, " << truth.robots.size()
            << " robot truth rows)\n"
            << format_report(report) << tracker_summary(tracker);
  if (!a.json.empty()) {
    write_text_file(a.json, report_json(report) + "\n");
  }
  if (!a.series.empty()) {
    std::ostringstream s;
    s << "t_s,ball_error_m\n" << std::fixed << std::setprecision(6);
    for (const auto& [t, e] : eval.ball_error_series()) s << t << "," << e << "\n";
    write_text_file(a.series, s.str());
  }
  if (r.problem) {
    std::cerr << "vigil eval: " << a.log << ": byte " << r.problem->offset << ": " << r.problem->message << "\n";
    return 1;
  }
  return 0;
}

void setup_eval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "Score the tracker against ground truth: errors, takeovers, ball track breaks, time to re-acquire, robot identity switches");
  cmd->add_option("log", args->log, "SSL log to track");
  cmd->add_option("--capture", args->capture, "capture prefix: PREFIX.log, PREFIX.sim_ball.csv, PREFIX.sim_robots.csv");
  cmd->add_option("--scenario", args->scenario, "simulate this scenario first (see vigil sim)");
  cmd->add_option("--seed", args->seed, "scenario seed")->capture_default_str();
  CLI::Option* duration = cmd->add_option("--duration", args->duration_s, "scenario length, s; with --live and --capture: play only the first this many seconds")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  CLI::Option* live = cmd->add_flag("--live", args->live,
                "play the capture in real time over loopback into a `vigil serve` process and score what it "
                "publishes, at each frame's timestamp, beside replay");
  cmd->add_option("--drift", args->live_args.drift, "--live: make vision's clock run this much slower (0.02: 2 %; "
                  "negative: faster)")
      ->check(CLI::Range(-0.05, 0.05))
      ->needs(live);
  cmd->add_option("--jitter-ms", args->live_args.jitter_ms, "--live: add an exponential latency of this mean, ms")
      ->check(CLI::Range(0.0, 100.0))
      ->needs(live);
  cmd->add_option("--rate", args->live_args.rate_hz, "--live: vigil serve --rate, Hz")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str()
      ->needs(live);
  cmd->add_option("--work", args->work, "where the simulated capture goes (default: a temporary folder)");
  cmd->add_option("--truth-ball", args->truth_ball, "ball truth CSV (frame_number,t_capture_s,x_mm,...)");
  cmd->add_option("--truth-robots", args->truth_robots, "robot truth CSV");
  cmd->add_option("--json", args->json, "write the metrics as JSON here (docs/outputs.md defines them)");
  cmd->add_option("--series", args->series, "write the primary ball's error over time (CSV) here");
  cmd->add_option("--config", args->config, "tracker options, YAML")->check(CLI::ExistingFile);
  cmd->callback([args, duration] {
    args->duration_given = duration->count() > 0;
    if (const int rc = run_eval(*args); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_eval);
}  // namespace vigil::cli
