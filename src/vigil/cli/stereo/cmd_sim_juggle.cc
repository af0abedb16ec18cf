// vigil sim juggle SCENARIO --out DIR [--seed N] [--duration S] [--fps HZ]
//   [--exposure S] [--ext .png|.pgm] [--width PX --height PX] [--balls N]
//   [--drag K] [--noise DN] [--radius M] [--input FILE] [--marker-truth] [--quiet]
// Renders a juggling scenario (one, two, high, cross, five, or mocap: the
// recorded juggling in --input) as a stereo image dataset with its truth
// (layout: stereo/sim/juggle_dataset.h).
#include "vigil/core/progress.h"
#include "vigil/cli/command_registry.h"

#include "vigil/stereo/sim/ball_renderer.h"
#include "vigil/stereo/sim/juggle_dataset.h"
#include "vigil/stereo/sim/juggle_rig.h"
#include "vigil/stereo/sim/juggle_scenario.h"
#include "vigil/stereo/sim/mocap_juggling.h"

#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

namespace vigil::cli {
namespace {

namespace fs = std::filesystem;

struct JuggleArgs {
  std::string scenario, out, input, ext = ".png";
  std::uint64_t seed = 1;
  double duration_s = 0.0;  // 0: 10 s, or the whole recording for mocap
  double fps = 60.0;
  double exposure_s = 0.004;
  int width = 1280, height = 1024;
  int balls = 0;
  double drag_per_m = 0.0;
  double noise_dn = 2.0;
  double radius_m = 0.035;
  bool marker_truth = false;  // mocap: render the marker, not the ball's centre
  bool quiet = false;
};

constexpr const char* kMocapRelative = "real/juggling/6_throws_minimal_tracking_loss.tsv";

// The shared recording, looked for where a checkout keeps it: under
// $VIGIL_SHARED_DATA, beside the working directory, or beside the checkout
// that holds this binary (build-*/vigil -> ../../shared/data).
std::string default_mocap_file() {
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("VIGIL_SHARED_DATA")) roots.emplace_back(env);
  roots.emplace_back("../shared/data");
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    roots.push_back(exe.parent_path() / "../../shared/data");
    roots.push_back(exe.parent_path() / "../shared/data");
  }
  for (const fs::path& r : roots)
    if (fs::exists(r / kMocapRelative, ec)) return (r / kMocapRelative).lexically_normal().string();
  return {};
}

int run_juggle(const JuggleArgs& a) {
  using Clock = std::chrono::steady_clock;
  sim::JuggleRigOptions rig_options;
  rig_options.width_px = a.width;
  rig_options.height_px = a.height;
  sim::JuggleScenario scene;
  CameraRig rig;
  std::vector<std::pair<std::string, std::string>> meta = {{"seed", std::to_string(a.seed)}};
  if (a.scenario == "mocap") {
    const std::string input = a.input.empty() ? default_mocap_file() : a.input;
    if (input.empty()) {
      std::cerr << fmt::format("vigil sim juggle mocap: no --input, and the shared recording ({}) is not under "
                               "$VIGIL_SHARED_DATA, ../shared/data or beside the checkout\n",
                               kMocapRelative);
      return 1;
    }
    const sim::QualisysReadResult tsv = sim::read_qualisys_tsv(input);
    if (!tsv.ok()) {
      std::cerr << "vigil sim juggle mocap: " << tsv.error << "\n";
      return 1;
    }
    sim::MocapOptions mo;
    mo.ball_centre = !a.marker_truth;
    const sim::MocapJuggling m = sim::analyse_mocap_juggling(tsv.data, mo);
    if (m.balls == 0) {
      std::cerr << "vigil sim juggle mocap: " << input << " has no ball sightings\n";
      return 1;
    }
    if (!a.quiet) std::cout << sim::describe(m);
    scene = sim::mocap_scenario(m, mo, a.radius_m, a.duration_s);
    Eigen::AlignedBox3d box = m.ball_box_W;
    box.min().array() -= a.radius_m;
    box.max().array() += a.radius_m;
    rig = sim::make_juggle_rig(sim::juggle_rig_for_volume(box, rig_options));
    meta.push_back({"input", input});
    meta.push_back({"mocap_flights", std::to_string(m.flights.size())});
    meta.push_back({"mocap_truth", a.marker_truth ? "marker" : "ball_centre"});
    meta.push_back({"gravity_m_s2", fmt::format("{:.6f}", mo.gravity_m_s2)});
  } else {
    rig = sim::make_juggle_rig(rig_options);
    sim::JuggleOptions jo;
    jo.name = a.scenario;
    jo.seed = a.seed;
    jo.duration_s = a.duration_s > 0.0 ? a.duration_s : 10.0;
    jo.ball_radius_m = a.radius_m;
    jo.drag_per_m = a.drag_per_m;
    jo.balls = a.balls;
    scene = sim::make_juggle_scenario(jo, rig);
    meta.push_back({"gravity_m_s2", fmt::format("{:.6f}", jo.gravity_m_s2)});
    meta.push_back({"drag_per_m", fmt::format("{:.6f}", jo.drag_per_m)});
    meta.push_back({"restitution", fmt::format("{:.6f}", jo.restitution)});
  }
  sim::RenderOptions ro;
  ro.noise_sigma_dn = a.noise_dn;
  meta.push_back({"noise_sigma_dn", fmt::format("{:.6f}", ro.noise_sigma_dn)});
  meta.push_back({"background_dn", fmt::format("{:.6f}", ro.background_dn)});
  meta.push_back({"ball_dn", fmt::format("{:.6f}", ro.ball_dn)});
  sim::BallRenderer renderer(rig, ro, a.seed);
  sim::JuggleDatasetOptions dso;
  dso.fps = a.fps;
  dso.exposure_s = a.exposure_s;
  dso.ext = a.ext;
  dso.meta = meta;
  const auto start = Clock::now();
  // A bar on a terminal, a line per tenth in a log file (core/progress.h).
  ProgressMeter meter("rendering " + a.scenario, "of the frames", std::cerr, ProgressMeter::style_for_stderr(a.quiet));
  auto progress = [&](double f) { meter.update(static_cast<std::size_t>(std::lround(100 * f)), 100); };
  const sim::JuggleDatasetSummary s = sim::write_juggle_dataset(a.out, scene, renderer, dso, progress);
  if (!s.ok()) {
    std::cerr << "\nvigil sim juggle: " << s.error << "\n";
    return 1;
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (!a.quiet)
    std::cout << fmt::format(
        "sim juggle {} (seed {}): {} ball(s), {:.2f} s, {} fields x {} cameras of {}x{} px -> {}; {} impacts, {} hand "
        "events; {} ball-views out of the image, {} occluded; {:.1f} ms per image (render + encode)\n",
        a.scenario, a.seed, scene.balls(), scene.duration_s(), s.fields, s.cameras, a.width, a.height, a.out, s.impacts,
        s.hand_events, s.out_of_view, s.occluded, 1e3 * wall_s / std::max<std::int64_t>(1, s.fields * s.cameras));
  return 0;
}

void add_sim_juggle(CLI::App& sim) {
  auto args = std::make_shared<JuggleArgs>();
  CLI::App* cmd = sim.add_subcommand("juggle", "Render a juggling scenario as a stereo image dataset with ground truth");
  std::string names;
  for (const auto& n : sim::juggle_scenario_names()) names += n + ", ";
  cmd->add_option("scenario", args->scenario, "one of: " + names + "mocap (the recorded juggling in --input)")->required();
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_option("--seed", args->seed, "random seed; the same seed gives byte-identical files");
  cmd->add_option("--duration", args->duration_s, "seconds to render (default 10; mocap: the whole recording)")
      ->check(CLI::Range(0.0, 3600.0));
  cmd->add_option("--fps", args->fps, "field rate, Hz (the paper's cameras: 60)")->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--exposure", args->exposure_s, "exposure per field, s (motion blur)")->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--ext", args->ext, "image format")->check(CLI::IsMember({".png", ".pgm"}));
  cmd->add_option("--width", args->width, "image width, px (intrinsics scale with it)")->check(CLI::Range(16, 8192));
  cmd->add_option("--height", args->height, "image height, px")->check(CLI::Range(16, 8192));
  cmd->add_option("--balls", args->balls, "number of balls (high: 1-3, five: 3, 5 or 7; default: the scenario's)");
  cmd->add_option("--drag", args->drag_per_m, "quadratic air drag k in a = -k|v|v, 1/m (default 0)")->check(CLI::Range(0.0, 0.99));
  cmd->add_option("--noise", args->noise_dn, "sensor noise sigma, DN")->check(CLI::Range(0.0, 63.0));
  cmd->add_option("--radius", args->radius_m, "ball radius, m")->check(CLI::Range(0.006, 0.19));
  cmd->add_option("--input", args->input, "mocap: a Qualisys TSV export (default: the shared recording)");
  cmd->add_flag("--marker-truth", args->marker_truth,
               "mocap: the truth and the rendered ball follow the marker, which circles a spinning ball's centre "
               "(default: the centre, as a camera sees it)");
  cmd->add_flag("--quiet", args->quiet, "no progress or summary");
  cmd->callback([args] {
    int rc = 0;
    try {
      rc = run_juggle(*args);
    } catch (const std::invalid_argument& e) {
      std::cerr << "vigil sim juggle: " << e.what() << "\n";
      rc = 2;
    }
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

// `vigil sim juggle` is one more scenario family of the simulator; `vigil`
// hands it to this binary, which knows only this family of `sim`.
void setup_sim_juggle(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("sim", "Simulate: juggling scenarios rendered as stereo images");
  cmd->require_subcommand(1);
  add_sim_juggle(*cmd);
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_sim_juggle);
}  // namespace vigil::cli
