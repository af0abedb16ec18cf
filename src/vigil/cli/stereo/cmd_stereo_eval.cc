// vigil stereo-eval --rig RIG.yaml --truth TRUTH_1KHZ.csv --tracks TRACKS.csv [--points POINTS.csv]
//                   [--events EVENTS.csv [--floor-hand-knots S] [--floor-gravity G]] [--json]
// Scores `vigil stereo` against the truth of a rendered scenario
// (`vigil sim juggle`): errors of the 1 kHz output, of the raw
// triangulation and of the observer, identity swaps, losses, re-entries;
// with the scenario's events, the oracle floor (stereo/eval/oracle_floor.h): what
// a causal estimator that knew every catch, throw and impact could reach on
// the same fields, so that a target below it is shown infeasible.
#include "vigil/core/output_file.h"
#include "vigil/cli/command_registry.h"
#include "vigil/stereo/eval/stereo_eval.h"
#include "vigil/stereo/sources/rig_file.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>

namespace vigil::cli {
namespace {

struct StereoEvalArgs {
  std::string rig, truth, tracks, points, events, json_out;
  bool json = false;
  double match_radius_m = 0.15;
  double hand_knot_interval_s = 0.0;
  double gravity_m_s2 = NAN;
};

int run_stereo_eval(const StereoEvalArgs& a) {
  const RigFileResult rig = read_rig_file(a.rig);
  if (!rig.ok()) {
    std::cerr << "vigil stereo-eval: " << rig.error << "\n";
    return 1;
  }
  StereoEvalOptions o;
  o.match_radius_m = a.match_radius_m;
  o.events = a.events;
  o.hand_knot_interval_s = a.hand_knot_interval_s;
  o.gravity_m_s2 = a.gravity_m_s2;
  StereoEvalResult r;
  try {
    r = evaluate_stereo(rig.rig, a.truth, a.tracks, a.points, o);
  } catch (const std::exception& e) {
    std::cerr << "vigil stereo-eval: " << e.what() << "\n";
    return 1;
  }
  if (a.json) {
    std::cout << r.json() << "\n";
  } else {
    std::cout << r.table();
  }
  if (!a.json_out.empty()) {
    write_text_file(a.json_out, r.json() + "\n");
  }
  return 0;
}

void setup_stereo_eval(CLI::App& app) {
  auto a = std::make_shared<StereoEvalArgs>();
  CLI::App* cmd = app.add_subcommand("stereo-eval", "Score `vigil stereo` tracks against a rendered scenario's truth");
  cmd->add_option("--rig", a->rig, "rig file of the scenario")->required()->check(CLI::ExistingFile);
  cmd->add_option("--truth", a->truth, "truth at 1 kHz (vigil sim juggle: DIR/truth_1khz.csv)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--tracks", a->tracks, "vigil stereo --out")->required()->check(CLI::ExistingFile);
  CLI::Option* points =
      cmd->add_option("--points", a->points, "vigil stereo --points (field-level scores)")->check(CLI::ExistingFile);
  cmd->add_option("--events", a->events,
                  "the scenario's hand events (vigil sim juggle: DIR/events.csv): adds the oracle floor")
      ->check(CLI::ExistingFile)
      ->needs(points);
  cmd->add_option("--floor-hand-knots", a->hand_knot_interval_s,
                  "the floor's holds: C1-joined cubics with knots this often, s (0: one cubic per hold)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--floor-gravity", a->gravity_m_s2,
                  "the floor's gravity, m/s^2 (default: the scenario's meta.yaml beside the truth, else 9.81)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--match-radius", a->match_radius_m, "a track this close follows a ball, m")->capture_default_str();
  cmd->add_flag("--json", a->json, "print JSON instead of the table");
  cmd->add_option("--json-out", a->json_out, "also write the JSON to this file");
  cmd->callback([a] {
    if (const int rc = run_stereo_eval(*a); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_stereo_eval);
}  // namespace vigil::cli
