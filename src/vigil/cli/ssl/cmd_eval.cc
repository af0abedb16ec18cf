// vigil eval: run the tracker on a log and score it against ground truth.
//   vigil eval --capture DIR/NAME        (NAME.log, NAME.sim_ball.csv, NAME.sim_robots.csv)
//   vigil eval LOG --truth-ball CSV [--truth-robots CSV]
//   vigil eval --scenario NAME [--seed N] [--duration S]   (simulated first, into --work)
#include "vigil/cli/command_registry.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/ssl/eval/tracking_eval.h"
#include "vigil/ssl/pipeline/log_replay.h"
#include "vigil/ssl/pipeline/sim_capture.h"
#include "vigil/ssl/sim/ssl_scenario.h"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>

#include <unistd.h>

namespace vigil::cli {
namespace {

struct EvalArgs {
  std::string capture, log, truth_ball, truth_robots, json, series, config;
  std::string scenario, work;
  std::uint64_t seed = 1;
  double duration_s = 60.0;
};

int run_eval(EvalArgs a) {
  if (!a.scenario.empty()) {
    // A scenario is simulated into a capture first, exactly as `vigil sim`
    // writes it, so that what is scored is what a log replay would see.
    sim::ScenarioOptions o;
    try {
      o = sim::scenario(a.scenario, a.seed, a.duration_s);
    } catch (const std::invalid_argument& e) {
      std::cerr << "vigil eval: " << e.what() << "\n";
      return 1;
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
  if (a.log.empty() || a.truth_ball.empty()) {
    std::cerr << "vigil eval: give --capture DIR/NAME, --scenario NAME, or a LOG with --truth-ball CSV\n";
    return 1;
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
    std::ofstream(a.json) << report_json(report) << "\n";
  }
  if (!a.series.empty()) {
    std::ofstream s(a.series);
    s << "t_s,ball_error_m\n" << std::fixed << std::setprecision(6);
    for (const auto& [t, e] : eval.ball_error_series()) s << t << "," << e << "\n";
  }
  if (r.problem) {
    std::cerr << "vigil eval: " << a.log << ": byte " << r.problem->offset << ": " << r.problem->message << "\n";
    return 2;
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
  cmd->add_option("--duration", args->duration_s, "scenario length, s")->check(CLI::Range(0.1, 3600.0))->capture_default_str();
  cmd->add_option("--work", args->work, "where the simulated capture goes (default: a temporary folder)");
  cmd->add_option("--truth-ball", args->truth_ball, "ball truth CSV (frame_number,t_capture_s,x_mm,...)");
  cmd->add_option("--truth-robots", args->truth_robots, "robot truth CSV");
  cmd->add_option("--json", args->json, "write the metrics as JSON here (docs/outputs.md defines them)");
  cmd->add_option("--series", args->series, "write the primary ball's error over time (CSV) here");
  cmd->add_option("--config", args->config, "tracker options, YAML")->check(CLI::ExistingFile);
  cmd->callback([args] {
    if (const int rc = run_eval(*args); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_eval);
}  // namespace vigil::cli
