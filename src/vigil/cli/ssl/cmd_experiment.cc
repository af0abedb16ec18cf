// vigil experiment lost-frames: the lost-frame experiment of the STOx's TDP
// (section 5, Fig. 8) on a capture with ground truth.
//   vigil experiment lost-frames --capture DIR/NAME [--runs N] [--seed S]
//         [--shares 0:0.95:0.05] [--csv OUT.csv] [--json OUT.json] [--config FILE]
//         [--threads N] [--skip-after-placement S] [--series RUN.csv --series-share P]
//         [--floor-event-dv V] [--floor-wall-margin M]
//   vigil experiment lost-frames LOG --truth-ball CSV ...
// vigil experiment chip-floor: the oracle floor of flying balls seen at
// their ground projections (ssl/eval/chip_floor.h) beside the tracker.
//   vigil experiment chip-floor --capture DIR/NAME [--config FILE] [--csv OUT.csv]
#include "vigil/cli/command_registry.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/ssl/eval/chip_floor.h"
#include "vigil/ssl/eval/lost_frames.h"
#include "vigil/core/output_file.h"
#include "vigil/core/progress.h"
#include "vigil/ssl/pipeline/log_replay.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace vigil::cli {
namespace {

struct LostFramesArgs {
  std::string capture, log, truth_ball, csv, json, config, series;
  double series_share = 0.5;
  double skip_after_placement_s = 0.0;
  double floor_event_dv_m_s = LostFramesOptions{}.floor_event_dv_m_s;
  double floor_wall_margin_m = LostFramesOptions{}.floor_wall_margin_m;
  std::string shares = "0:0.95:0.05";
  int runs = 100;
  std::uint64_t seed = 1;
  int threads = 1;
  bool quiet = false;
};

/// "a:b:step" (inclusive, b reached within step/1000) or "x,y,z".
std::vector<double> parse_shares(const std::string& text) {
  auto number = [&](const std::string& s) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size()) throw std::invalid_argument("'" + s + "' is not a number in --shares " + text);
    return v;
  };
  std::vector<double> out;
  if (text.find(':') != std::string::npos) {
    std::vector<std::string> parts;
    std::stringstream ss(text);
    for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
    if (parts.size() != 3) throw std::invalid_argument("--shares wants START:STOP:STEP, got " + text);
    const double a = number(parts[0]), b = number(parts[1]), step = number(parts[2]);
    if (!(step > 0)) throw std::invalid_argument("--shares: STEP must be > 0");
    for (long k = 0;; ++k) {
      const double x = a + static_cast<double>(k) * step;
      if (x > b + step * 1e-3) break;
      out.push_back(std::round(x * 1e9) / 1e9);
    }
  } else {
    std::stringstream ss(text);
    for (std::string p; std::getline(ss, p, ',');) out.push_back(number(p));
  }
  if (out.empty()) throw std::invalid_argument("--shares " + text + " gives no share");
  for (double x : out)
    if (x < 0 || x > 1) throw std::invalid_argument(fmt::format("--shares: {} is not in [0, 1]", x));
  return out;
}

int run_lost_frames(LostFramesArgs a) {
  if (!a.capture.empty()) {
    a.log = a.capture + ".log";
    if (a.truth_ball.empty()) a.truth_ball = a.capture + ".sim_ball.csv";
  }
  if (a.log.empty() || a.truth_ball.empty()) {
    std::cerr << "vigil experiment lost-frames: give --capture DIR/NAME, or a LOG with --truth-ball CSV\n";
    return 2;
  }
  LostFramesOptions o;
  try {
    o.shares = parse_shares(a.shares);
  } catch (const std::invalid_argument& e) {
    std::cerr << "vigil experiment lost-frames: " << e.what() << "\n";
    return 2;
  }
  o.runs = a.runs;
  o.base_seed = a.seed;
  o.threads = a.threads;
  o.skip_after_placement_s = a.skip_after_placement_s;
  o.floor_event_dv_m_s = a.floor_event_dv_m_s;
  o.floor_wall_margin_m = a.floor_wall_margin_m;

  const GroundTruth truth = read_ground_truth(a.truth_ball, "");
  const VisionInputs inputs = load_vision_inputs(a.log);
  if (inputs.read.problem)
    std::cerr << "vigil experiment lost-frames: " << a.log << ": byte " << inputs.read.problem->offset << ": "
              << inputs.read.problem->message << " (using the part before it)\n";
  const LostFramesExperiment experiment(inputs, truth, tracker_options_from(a.config), o);

  const std::string name = std::filesystem::path(a.capture.empty() ? a.log : a.capture).stem().string();
  ProgressMeter meter("lost frames " + name, "runs", std::cerr, ProgressMeter::style_for_stderr(a.quiet));
  auto progress = [&](std::size_t done, std::size_t total) { meter.update(done, total); };
  const LostFramesResult r = experiment.run(progress);

  std::cout << fmt::format(
      "lost frames on {}: {} frames ({} with a ball detection), {} detection packets ({} matching no truth row); "
      "{} placements{}; {} runs per share, seeds {}..{}; {:.1f} s\n",
      a.log, r.frames, r.frames_with_ball, r.camera_frames, r.unmatched_camera_frames, r.placements,
      r.scored_frames == r.frames ? std::string()
                                  : fmt::format(" ({} frames after them not scored)", r.frames - r.scored_frames),
      r.runs, a.seed,
      a.seed + static_cast<std::uint64_t>(a.runs) - 1, r.wall_s);
  std::cout << fmt::format(
      "floor: {} events in the truth (velocity change > {} m/s, or a placement); {} wall bounces not counted{}\n",
      r.floor_events, o.floor_event_dv_m_s, r.floor_wall_bounces,
      r.floor_geometry ? std::string() : std::string(" (no geometry in the log: the default field's walls)"));
  std::cout << "rmse_del: RMSE of the primary ball on the deleted frames (mean over runs); <100mm: share of all "
               "frames within 100 mm;\nfloor: the causal oracle floor, the truth continued from the last event "
               "seen (a tracker that foresaw all but the kicks and touches it has not seen);\nnoisy: floor_noisy, the "
               "floor that also knows when and where each kick happened but learns its velocity from the noisy "
               "sightings since;\ngain: hold-last rmse_del / vigil rmse_del\n";
  std::cout << format_lost_frames_table(r);
  if (!a.csv.empty()) {
    write_text_file(a.csv, lost_frames_csv(r));
  }
  if (!a.json.empty()) {
    write_text_file(a.json, lost_frames_json(r, name) + "\n");
  }
  if (!a.series.empty()) {
    std::vector<LostFramesSeriesRow> series;
    const LostFramesRun run = experiment.run_once(a.series_share, a.seed, &series);
    write_text_file(a.series, lost_frames_series_csv(series));
    std::cout << fmt::format("series of the run at share {} with seed {} ({} frames deleted) -> {}\n", a.series_share,
                             a.seed, run.deleted.size(), a.series);
  }
  return 0;
}

struct ChipFloorArgs {
  std::string capture, log, truth_ball, config, csv;
  ChipFloorOptions options;
};

int run_chip_floor(ChipFloorArgs a) {
  if (!a.capture.empty()) {
    a.log = a.capture + ".log";
    if (a.truth_ball.empty()) a.truth_ball = a.capture + ".sim_ball.csv";
  }
  if (a.log.empty() || a.truth_ball.empty()) {
    std::cerr << "vigil experiment chip-floor: give --capture DIR/NAME, or a LOG with --truth-ball CSV\n";
    return 2;
  }
  const GroundTruth truth = read_ground_truth(a.truth_ball, "");
  const VisionInputs inputs = load_vision_inputs(a.log);
  if (inputs.read.problem)
    std::cerr << "vigil experiment chip-floor: " << a.log << ": byte " << inputs.read.problem->offset << ": "
              << inputs.read.problem->message << " (using the part before it)\n";
  const ChipFloorResult r = chip_floor(inputs, truth, tracker_options_from(a.config), a.options);
  std::cout << "chip floor on " << a.log << "\n" << format_chip_floor(r, a.options);
  if (r.flights.empty()) std::cout << "(no flight in the truth: nothing to bound)\n";
  if (!a.csv.empty()) {
    std::ostringstream out;
    out << "t_s,flight,frames_since_launch,sightings,determined,floor_error_m,tracker_error_m\n";
    for (const ChipFloorInstant& in : r.instants)
      out << fmt::format("{:.6f},{},{},{},{},{},{}\n", in.t_s, in.flight, in.frames_since_launch, in.sightings,
                         in.determined ? 1 : 0,
                         in.determined ? fmt::format("{:.6f}", in.floor_error_m) : std::string(),
                         std::isnan(in.tracker_error_m) ? std::string() : fmt::format("{:.6f}", in.tracker_error_m));
    write_text_file(a.csv, out.str());
  }
  return 0;
}

void setup_experiment(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("experiment", "Reproducible experiments on captures with ground truth");
  cmd->require_subcommand(1);

  auto args = std::make_shared<LostFramesArgs>();
  CLI::App* lf = cmd->add_subcommand(
      "lost-frames",
      "Delete a share of the frames' ball detections; vigil vs holding the last position and two causal oracle floors, "
      "noise-free and noisy (TDP Fig. 8)");
  lf->add_option("log", args->log, "SSL log to track")->check(CLI::ExistingFile);
  lf->add_option("--capture", args->capture, "capture prefix: PREFIX.log and PREFIX.sim_ball.csv");
  lf->add_option("--truth-ball", args->truth_ball, "ball truth CSV (frame_number,t_capture_s,x_mm,...)");
  lf->add_option("--runs", args->runs, "runs per share (default 100, as in the paper)")->check(CLI::Range(1, 100000));
  lf->add_option("--seed", args->seed, "run r uses seed S + r (default 1)");
  lf->add_option("--shares", args->shares, "START:STOP:STEP or a comma list (default 0:0.95:0.05)");
  lf->add_option("--threads", args->threads, "worker threads, 0: one per core (default 1; results do not depend on it)")
      ->check(CLI::Range(0, 1024));
  lf->add_option("--csv", args->csv, "write the table (one row per share and method) here");
  lf->add_option("--json", args->json, "write the results as JSON here");
  lf->add_option("--skip-after-placement", args->skip_after_placement_s,
                 "do not score the frames this many seconds after each placement (truth jump > 0.3 m); default 0")
      ->check(CLI::Range(0.0, 60.0));
  lf->add_option("--floor-event-dv", args->floor_event_dv_m_s,
                 "floor: a truth velocity change above this between frames is an unforeseeable event, m/s "
                 "(default 0.5)")
      ->check(CLI::Range(1e-6, 1000.0));
  lf->add_option("--floor-wall-margin", args->floor_wall_margin_m,
                 "floor: a velocity change this close to a boundary wall (or beyond it) is a predictable bounce, m "
                 "(default 0.25)")
      ->check(CLI::Range(0.0, 10.0));
  lf->add_option("--series", args->series, "also write one run's per-frame estimates and errors (CSV) here");
  lf->add_option("--series-share", args->series_share, "the share of that run (default 0.5; its seed is --seed)")
      ->check(CLI::Range(0.0, 1.0));
  lf->add_option("--config", args->config, "tracker options, YAML")->check(CLI::ExistingFile);
  lf->add_flag("--quiet", args->quiet,
              "no progress (otherwise a bar on a terminal, a line per tenth of the runs elsewhere)");
  lf->callback([args] {
    if (const int rc = run_lost_frames(*args); rc != 0) throw CLI::RuntimeError(rc);
  });
  auto cf = std::make_shared<ChipFloorArgs>();
  CLI::App* fl = cmd->add_subcommand(
      "chip-floor", "How well flights seen at their ground projections can be known at all (an oracle), beside vigil");
  fl->add_option("log", cf->log, "SSL log")->check(CLI::ExistingFile);
  fl->add_option("--capture", cf->capture, "capture prefix: PREFIX.log and PREFIX.sim_ball.csv");
  fl->add_option("--truth-ball", cf->truth_ball, "ball truth CSV (frame_number,t_capture_s,x_mm,...)");
  fl->add_option("--config", cf->config, "tracker options, YAML")->check(CLI::ExistingFile);
  fl->add_option("--csv", cf->csv, "write one row per instant in flight here");
  fl->add_option("--flight-braking", cf->options.flight_braking_m_s2,
                 "horizontal braking in the air, m/s^2 (default 0.45, grSim's)")
      ->check(CLI::Range(0.0, 10.0));
  fl->add_option("--launch-sigma", cf->options.launch_sigma_m, "how well the oracle knows the launch point, m (0.001)")
      ->check(CLI::Range(1e-6, 1.0));
  fl->add_option("--elevation-prior", cf->options.elevation_prior_deg,
                 "launch elevation prior's mean, deg (used with --elevation-sigma > 0)")
      ->check(CLI::Range(0.0, 90.0));
  fl->add_option("--elevation-sigma", cf->options.elevation_sigma_deg,
                 "launch elevation prior's 1-sigma, deg; 0: none; default: the flights' own mean and spread")
      ->check(CLI::Range(0.0, 90.0));
  fl->add_flag("--elevation-per-flight", cf->options.elevation_per_flight,
              "the prior's mean is each flight's own true launch angle (sigma 1 deg unless --elevation-sigma)");
  fl->add_option("--min-launch-vz", cf->options.min_launch_vz_m_s, "slower hops are not flights, m/s (default 0.8)")
      ->check(CLI::Range(0.0, 20.0));
  fl->callback([cf] {
    if (const int rc = run_chip_floor(*cf); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_experiment);
}  // namespace vigil::cli
