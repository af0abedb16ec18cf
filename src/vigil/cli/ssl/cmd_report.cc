// vigil report --out REPORT.html (--scenario NAME [--seed N] [--duration S] | --capture PREFIX)
//     [--runs N] [--shares SPEC] [--threads N] [--skip-after-placement S]
//     [--work DIR] [--config FILE] [--python PATH] [--scripts DIR] [--quiet]
//
// One command from a scenario (or a capture with truth) to one HTML page.
// It runs the documented commands one after the other, as child processes
// of this same binary (sim, replay, eval, experiment lost-frames), keeps
// every file they write in the work folder, plots them with the project's
// matplotlib scripts and embeds the plots and the metrics in the page. Each
// step is thus exactly what a user would type, and the page lists the
// command lines, so every number in it can be reproduced by hand.
#include "vigil/core/output_file.h"
#include "vigil/cli/child_process.h"
#include "vigil/cli/command_registry.h"
#include "vigil/ssl/eval/report_html.h"

#include <fmt/format.h>

#include <unistd.h>

#include <cerrno>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

namespace vigil::cli {
namespace {

namespace fs = std::filesystem;

struct ReportArgs {
  std::string out, scenario, capture, work, config, scripts, python = "/usr/bin/python3";
  std::string shares = "0:0.95:0.05";
  std::uint64_t seed = 7;
  double duration_s = 60.0;
  int runs = 100;
  int threads = 0;
  double skip_after_placement_s = 1.0;
  bool quiet = false;
};

using Output = ChildOutput;

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The folder holding scripts/plot_tracks.py: given, or found upwards from
/// this binary (build/vigil -> scripts/); "" when not found.
fs::path find_scripts(const std::string& given) {
  if (!given.empty()) return given;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  for (fs::path d = exe.parent_path(); !d.empty(); d = d.parent_path()) {
    if (fs::exists(d / "scripts" / "plot_tracks.py")) return d / "scripts";
    if (d == d.root_path()) break;
  }
  return {};
}

std::string quoted(const std::vector<std::string>& argv) {
  std::string s;
  for (const std::string& a : argv) {
    const bool plain = a.find_first_of(" \t\"'$\\") == std::string::npos && !a.empty();
    s += (s.empty() ? "" : " ") + (plain ? a : "'" + a + "'");
  }
  return s;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

int run_report(const ReportArgs& a) {
  if (a.scenario.empty() == a.capture.empty()) {
    std::cerr << "vigil report: give either --scenario NAME or --capture PREFIX\n";
    return 2;
  }
  const fs::path out = a.out;
  const fs::path work = a.work.empty() ? out.parent_path() / (out.stem().string() + "_files") : fs::path(a.work);
  // A report that fails leaves nothing behind: the data folder goes again
  // unless it was there before.
  struct RemoveUnlessKept {
    fs::path dir;
    bool created = false, keep = false;
    ~RemoveUnlessKept() {
      std::error_code ec;
      if (created && !keep) fs::remove_all(dir, ec);
    }
  } work_folder{work, !fs::exists(work)};
  fs::create_directories(work);
  std::error_code ec;
  const std::string self = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) {
    std::cerr << "vigil report: cannot find this binary (/proc/self/exe): " << ec.message() << "\n";
    return 1;
  }

  const std::string name = a.scenario.empty() ? fs::path(a.capture).filename().string() : a.scenario;
  const std::string capture = a.scenario.empty() ? a.capture : (work / name).string();
  const std::string w = (work / name).string();  // prefix of everything this report writes
  std::vector<std::string> config;
  if (!a.config.empty()) config = {"--config", a.config};

  ReportPage page;
  const int steps = a.scenario.empty() ? 4 : 5;
  int step = 0;
  // Runs one step; the command line (with "vigil" for this binary) goes into the page.
  auto vigil = [&](const std::string& what, std::vector<std::string> args, Output output) {
    args.insert(args.begin(), self);
    std::vector<std::string> shown = args;
    shown[0] = "vigil";
    page.commands.push_back(quoted(shown));
    if (!a.quiet) std::cerr << fmt::format("vigil report [{}/{}] {}: {}\n", ++step, steps, what, quoted(shown));
    const int rc = run_child(args, output);
    if (rc != 0) std::cerr << fmt::format("vigil report: step '{}' failed (exit {})\n", what, rc);
    return rc == 0;
  };
  const Output chatty = a.quiet ? Output::kHideStdout : Output::kShow;

  if (!a.scenario.empty()) {
    if (!vigil("simulate", {"sim", a.scenario, "--seed", std::to_string(a.seed), "--duration", fmt::format("{}", a.duration_s),
                            "--out", capture + ".log"} , chatty))
      return 1;
  }
  std::vector<std::string> replay = {"replay", capture + ".log", "--out", w + ".tracked.log", "--csv", w + ".balls.csv",
                                     "--csv-robots", w + ".robots.csv", "--quiet"};
  replay.insert(replay.end(), config.begin(), config.end());
  if (!vigil("track", replay, chatty)) return 1;
  std::vector<std::string> eval = {"eval", "--capture", capture, "--json", w + ".eval.json", "--series", w + ".ball_error.csv"};
  eval.insert(eval.end(), config.begin(), config.end());
  // The scores are what the user waits for: always shown unless --quiet.
  if (!vigil("score against the truth", eval, chatty)) return 1;
  std::vector<std::string> lost = {"experiment", "lost-frames", "--capture", capture, "--runs", std::to_string(a.runs),
                                   "--shares", a.shares, "--threads", std::to_string(a.threads),
                                   "--skip-after-placement", fmt::format("{}", a.skip_after_placement_s),
                                   "--csv", w + ".lost_frames.csv", "--json", w + ".lost_frames.json"};
  lost.insert(lost.end(), config.begin(), config.end());
  if (a.quiet) lost.push_back("--quiet");
  if (!vigil("lost-frame experiment", lost, chatty)) return 1;

  try {
    page.eval = nlohmann::json::parse(read_file(w + ".eval.json"));
    page.lost_frames = nlohmann::json::parse(read_file(w + ".lost_frames.json"));
  } catch (const nlohmann::json::exception& e) {
    std::cerr << "vigil report: cannot read the metrics JSON in " << work << ": " << e.what() << "\n";
    return 1;
  }

  // Plots: matplotlib through the project's scripts; without it the page
  // still carries every table, and says why the pictures are missing.
  ++step;
  bool plot_failed = false;
  const fs::path scripts = find_scripts(a.scripts);
  const bool have_python = run_child({a.python, "-c", "import matplotlib"}, Output::kHideAll) == 0;
  if (scripts.empty()) {
    page.notices.push_back("No plots: the plotting scripts (scripts/plot_tracks.py) were not found beside this vigil "
                           "binary; give --scripts DIR.");
  } else if (!have_python) {
    page.notices.push_back(fmt::format("No plots: {} cannot import matplotlib (on Debian: apt-get install "
                                       "python3-matplotlib, or give --python PATH). The tables are complete.",
                                       a.python));
  } else {
    if (!a.quiet) std::cerr << fmt::format("vigil report [{}/{}] plots with {} and {}\n", step, steps, a.python, scripts.string());
    auto plot = [&](std::vector<std::string> args, const std::string& png, const std::string& caption,
                    std::vector<ReportFigure>& into) {
      args.insert(args.begin(), a.python);
      page.commands.push_back(quoted(args));
      fs::remove(png);  // a picture left by an earlier report must not stand in for a failed plot
      const int rc = run_child(args, Output::kHideStdout);
      if (rc != 0 || !fs::exists(png)) {
        plot_failed = true;
        const std::string why = fmt::format("Plot failed (exit {}): {}", rc, quoted(args));
        std::cerr << "vigil report: " << why << "\n";
        page.notices.push_back(why);
        return;
      }
      into.push_back({caption, read_file(png)});
    };
    fs::remove(w + ".robots.png");
    plot({(scripts / "plot_tracks.py").string(), w + ".balls.csv", capture + ".sim_ball.csv", "--out", w + ".tracks.png",
          "--title", name, "--robots", w + ".robots.csv", "--truth-robots", capture + ".sim_robots.csv",
          "--robots-out", w + ".robots.png"},
         w + ".tracks.png", "The primary ball: field view of the track against the truth, and its error over time.",
         page.track_figures);
    if (fs::exists(w + ".robots.png")) page.track_figures.push_back(
        {"Robots: field view of every robot's track against its truth, and the position error over time.",
         read_file(w + ".robots.png")});
    plot({(scripts / "plot_lost_frames.py").string(), w + ".lost_frames.csv", "--out", w + ".lost_frames.png", "--no-svg",
          "--capture", name},
         w + ".lost_frames.png",
         "Lost-frame experiment: vigil against holding the last position, beside the causal oracle floors "
         "(noise-free, and learning each kick's velocity from the noisy sightings).",
         page.lost_frames_figures);
  }
  if (!page.notices.empty() && !a.quiet)
    for (const std::string& n : page.notices) std::cerr << "vigil report: " << n << "\n";

  page.title = "vigil report: " + name;
  page.subtitle = a.scenario.empty()
                      ? fmt::format("Capture {}; ", a.capture)
                      : fmt::format("Simulated scenario '{}', seed {}, {} s; ", a.scenario, a.seed, a.duration_s);
  page.subtitle += (a.config.empty() ? std::string("default tracker options") : "tracker options from " + a.config) +
                   "; made " + utc_now() + ".";
  const std::string html = render_report_html(page);
  write_text_file(out.string(), html);
  work_folder.keep = true;
  const std::size_t images = page.track_figures.size() + page.lost_frames_figures.size();
  std::cout << fmt::format("report -> {} ({:.0f} kB, {} images embedded; data in {})\n", out.string(),
                           static_cast<double>(html.size()) / 1024.0, images, work.string());
  return plot_failed ? 1 : 0;  // the page is written, with every table; it says which plot failed
}

void setup_report(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Simulate (or take a capture), track, score, run the lost-frame experiment: one HTML page");
  cmd->add_option("--out", args->out, "the HTML page to write (self-contained: images embedded)")->required();
  cmd->add_option("--scenario", args->scenario, "simulate this scenario (see `vigil sim --help`)");
  cmd->add_option("--capture", args->capture, "or use this capture: PREFIX.log, PREFIX.sim_ball.csv, PREFIX.sim_robots.csv");
  cmd->add_option("--seed", args->seed, "scenario seed (default 7)");
  cmd->add_option("--duration", args->duration_s, "simulated seconds (default 60)")->check(CLI::Range(0.1, 3600.0));
  cmd->add_option("--runs", args->runs, "lost-frame runs per share (default 100)")->check(CLI::Range(1, 100000));
  cmd->add_option("--shares", args->shares, "lost-frame shares, START:STOP:STEP or a list (default 0:0.95:0.05)");
  cmd->add_option("--threads", args->threads, "experiment threads, 0: one per core (default 0)")->check(CLI::Range(0, 1024));
  cmd->add_option("--skip-after-placement", args->skip_after_placement_s,
                  "lost frames: do not score this long after a placement, s (default 1; 0 scores all)")
      ->check(CLI::Range(0.0, 60.0));
  cmd->add_option("--work", args->work, "folder for the log, CSVs, JSON and plots (default: OUT's name + _files)");
  cmd->add_option("--config", args->config, "tracker options, YAML")->check(CLI::ExistingFile);
  cmd->add_option("--python", args->python, "Python with matplotlib (default /usr/bin/python3, Debian's)");
  cmd->add_option("--scripts", args->scripts, "folder with plot_tracks.py and plot_lost_frames.py (default: found "
                                              "beside the binary)");
  cmd->add_flag("--quiet", args->quiet, "only errors and the final line");
  cmd->callback([args] {
    if (const int rc = run_report(*args); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_report);
}  // namespace vigil::cli
