// vigil stereo --rig RIG.yaml --cam NAME=PATH ... [--impacts FILE] --out TRACKS.csv [--rate 1000]
// The juggling sensor on recorded (or live) images: attention windows,
// stereo, the ballistic observer, and a fixed-rate latency-compensated
// output. Per-field statistics go to a second file (--fields, by default
// TRACKS.fields.csv); windows and raw triangulations on request.
#include "vigil/cli/stop_signal.h"
#include "vigil/cli/command_registry.h"
#include "vigil/stereo/sources/live_camera_source.h"
#include "vigil/stereo/pipeline/stereo_run.h"
#include "vigil/stereo/sources/impacts_file.h"
#include "vigil/stereo/sources/rig_file.h"

#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>
#include <memory>

#include <unistd.h>

namespace vigil::cli {
namespace {

struct StereoArgs {
  std::string rig, impacts, out, fields, windows, raw;
  std::vector<std::string> cams;
  double rate_hz = 1000.0;
  double latency_s = -1.0;
  double exposure_s = 0.0;
  double tolerance_s = 0.002;
  int balls = 0;
  int threshold = 40;
  int support_threshold = StereoTrackerOptions{}.windows.support_threshold;  // 0: the binary centroid
  /// The renders' centroid scatter at full resolution: the sub-pixel
  /// centroid against the true projections on `two` reads 0.09 / 0.15 px
  /// (x / y, step 1), the binary one 0.08 / 0.13 px, both far above
  /// CentroidNoise's 0.05 px default (made for hard-edged test discs). An
  /// R below the real scatter makes the observer follow each centroid.
  double centroid_sigma_px = 0.12;
  double ball_radius_m = 0.035;
  double drag_per_m = 0.0;
  double accel_sigma_m_s2 = BallisticFilterOptions{}.accel_sigma_m_s2;
  double restitution = 0.8;
  double restitution_sigma = BallisticFilterOptions{}.restitution_sigma;
  double impact_velocity_sigma_m_s = BallisticFilterOptions{}.impact_velocity_sigma_m_s;
  double manoeuvre_sigma_m_s = StereoTrackerOptions{}.manoeuvre_velocity_sigma_m_s;
  bool no_impact_detection = false;
  bool no_held_mode = false;
  bool no_quiet_mode = false;
  bool no_wide_look = false;
  double held_jerk_sigma_m_s3 = -1.0;  // < 0: the options' default
  double held_accel_sigma_m_s2 = HeldModelOptions{}.accel_sigma_m_s2;
  double mean_flight_s = HeldModelOptions{}.mean_flight_s;
  double mean_held_s = HeldModelOptions{}.mean_held_s;
  bool no_impact_learning = false;
  double quiet_accel_sigma_m_s2 = BallisticFilterOptions{}.quiet.accel_sigma_m_s2;
  bool no_sphere_centroid = false;
  bool quiet = false;
};

std::string default_fields_path(const std::string& out) {
  const std::string suffix = ".csv";
  if (out.size() > suffix.size() && out.compare(out.size() - suffix.size(), suffix.size(), suffix) == 0)
    return out.substr(0, out.size() - suffix.size()) + ".fields.csv";
  return out + ".fields.csv";
}

int run_stereo_command(const StereoArgs& a) {
  const RigFileResult rig = read_rig_file(a.rig);
  if (!rig.ok()) {
    std::cerr << "vigil stereo: " << rig.error << "\n";
    return 1;
  }
  // --cam NAME=PATH, one per rig camera, in any order.
  std::map<int, std::string> paths;
  for (const std::string& spec : a.cams) {
    const auto eq = spec.find('=');
    if (eq == std::string::npos) {
      std::cerr << "vigil stereo: --cam '" << spec << "' is not NAME=PATH\n";
      return 2;
    }
    const std::string name = spec.substr(0, eq);
    const int index = rig.rig.index_of(name);
    if (index < 0) {
      std::cerr << "vigil stereo: --cam " << name << ": no camera of that name in " << a.rig << "\n";
      return 2;
    }
    if (paths.count(index)) {
      std::cerr << "vigil stereo: --cam " << name << " given twice\n";
      return 2;
    }
    paths[index] = spec.substr(eq + 1);
  }
  if (static_cast<int>(paths.size()) != rig.rig.size()) {
    std::cerr << "vigil stereo: the rig has " << rig.rig.size() << " cameras; give --cam NAME=PATH for each (got "
              << paths.size() << ")\n";
    return 2;
  }
  std::vector<std::unique_ptr<ImageSource>> sources;
  for (const auto& [index, path] : paths) {
    std::string error;
    auto source = open_image_source(path, &error);
    if (!source) {
      std::cerr << "vigil stereo: camera " << rig.rig.camera(index).name << ": " << error << "\n";
      return 1;
    }
    sources.push_back(std::move(source));
  }
  std::vector<ImpactReport> impacts;
  if (!a.impacts.empty()) {
    const ImpactsFile f = read_impacts_file(a.impacts);
    if (!f.ok()) {
      std::cerr << "vigil stereo: " << f.error << "\n";
      return 1;
    }
    for (const std::string& p : f.problems) std::cerr << "vigil stereo: " << a.impacts << ": " << p << " (skipped)\n";
    impacts = f.impacts;
  }

  StereoTrackerOptions o;
  o.exposure_s = a.exposure_s;
  o.expected_balls = a.balls;
  o.ball_radius_m = a.ball_radius_m;
  o.flight.drag_per_m = a.drag_per_m;
  o.flight.accel_sigma_m_s2 = a.accel_sigma_m_s2;
  o.flight.restitution = a.restitution;
  o.flight.restitution_sigma = a.restitution_sigma;
  o.flight.impact_velocity_sigma_m_s = a.impact_velocity_sigma_m_s;
  o.manoeuvre_velocity_sigma_m_s = a.manoeuvre_sigma_m_s;
  o.windows.threshold = static_cast<std::uint8_t>(a.threshold);
  o.windows.support_threshold = static_cast<std::uint8_t>(a.support_threshold);
  o.windows.centroid_noise.sigma0_px = a.centroid_sigma_px;
  o.search.threshold = static_cast<std::uint8_t>(a.threshold);
  o.detect_impacts = !a.no_impact_detection;
  o.flight.held.enabled = !a.no_held_mode;
  o.flight.quiet.enabled = !a.no_quiet_mode;
  o.wide_look = !a.no_wide_look;
  if (a.held_jerk_sigma_m_s3 >= 0.0) o.flight.held.jerk_sigma_m_s3 = a.held_jerk_sigma_m_s3;
  o.flight.held.accel_sigma_m_s2 = a.held_accel_sigma_m_s2;
  o.flight.held.mean_flight_s = a.mean_flight_s;
  o.flight.held.mean_held_s = a.mean_held_s;
  o.learn_impact_law = !a.no_impact_learning;
  o.flight.quiet.accel_sigma_m_s2 = a.quiet_accel_sigma_m_s2;
  o.sphere_centroid = !a.no_sphere_centroid;
  std::unique_ptr<StereoTracker> tracker;
  try {
    tracker = std::make_unique<StereoTracker>(rig.rig, o);
  } catch (const std::exception& e) {
    std::cerr << "vigil stereo: " << e.what() << "\n";
    return 1;
  }
  FrameMatcher matcher(std::move(sources), a.tolerance_s);
  StereoCsvWriter out(a.out, a.fields.empty() ? default_fields_path(a.out) : a.fields, a.windows, a.raw);

  StereoRunOptions ro;
  ro.rate_hz = a.rate_hz;
  ro.latency_s = a.latency_s;
  const bool tty = isatty(STDERR_FILENO);
  ro.on_field = [&](const FieldReport& r, long n) {
    if (!a.quiet && tty && n % 30 == 0)
      std::cerr << "\rvigil stereo: " << n << " fields, t = " << r.t_capture_s << " s, " << r.tracked
                << " balls   " << std::flush;
  };
  // Ctrl-C ends a live run like the end of a recording: the files are
  // completed and moved into place. A run over files is only cut short by
  // it: its outputs are not written (the old files stay), and it fails.
  const bool live = std::any_of(paths.begin(), paths.end(), [](const auto& kv) { return is_live_source(kv.second); });
  stop_on_signals();
  ro.should_stop = [] { return stop_requested().load(); };
  const auto t0 = std::chrono::steady_clock::now();
  const StereoRunSummary s = run_stereo(matcher, impacts, *tracker, out, ro);
  if (stop_requested() && !live) {
    out.discard();
    std::cerr << "vigil stereo: interrupted: no output written (" << a.out << " and the others keep what they had)\n";
    return 1;
  }
  out.close();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet) {
    if (tty) std::cerr << "\n";
    const double fields = std::max<long>(1, s.fields);
    std::cout << "stereo: " << s.fields << " fields (" << s.first_t_s << " to " << s.last_t_s << " s), "
              << s.outputs << " outputs at " << a.rate_hz << " Hz, latency " << s.latency_s * 1e3 << " ms, "
              << wall << " s\n"
              << "  pixels per field: windows " << s.window_pixels / fields << ", search "
              << s.search_pixels / fields << " (" << s.searches << " searches)\n"
              << "  windows: " << s.windows << " (valid " << s.valid << ", empty " << s.empty << ", not a ball "
              << s.not_a_ball << ", truncated " << s.truncated << ", out of frame " << s.out_of_frame
              << "; second looks at cut blobs " << s.second_looks << ", of them cut by the image border "
              << s.edge_cuts << "; failed windows placed again for the hand model too " << s.wide_looks << ")\n"
              << "  balls: acquired " << s.acquired << ", lost " << s.lost << ", re-acquired " << s.reacquired
              << "; impacts reported " << s.impacts_reported << ", detected " << s.impacts_detected
              << "; manoeuvre retries " << s.manoeuvres << " (undone the field after " << s.manoeuvres_undone
              << ")\n";
    const ImpactLawEstimator& learner = tracker->impact_law_estimator();
    const ImpactLaw law = tracker->impact_law();
    std::cout << "  impact law: restitution " << law.restitution << " +- " << law.restitution_sigma
              << ", residual " << law.residual_sigma_m_s << " m/s ("
              << (learner.learned() ? "learned from " : "configured; usable impacts so far ") << learner.samples()
              << (learner.rejected() > 0 ? ", " + std::to_string(learner.rejected()) + " unusable" : std::string())
              << ")\n";
    for (const auto& src : matcher.sources()) {
      const ImageSourceStats& st = src->stats();
      std::cout << "  " << src->describe() << ": " << st.frames << " frames";
      if (st.unreadable || st.bad_times) std::cout << ", " << st.unreadable << " unreadable, " << st.bad_times << " bad times";
      if (st.dropped) std::cout << ", " << st.dropped << " dropped (the tracker was slower than the camera)";
      std::cout << "\n";
      for (const std::string& p : st.problems) std::cerr << "vigil stereo: " << p << "\n";
    }
    if (s.unmatched_frames) std::cout << "  " << s.unmatched_frames << " frames had no partner and were dropped\n";
  }
  if (s.fields == 0) std::cerr << "vigil stereo: no field was read from the cameras\n";
  return s.fields > 0 ? 0 : 1;
}

void setup_stereo(CLI::App& app) {
  auto a = std::make_shared<StereoArgs>();
  CLI::App* cmd = app.add_subcommand("stereo", "Track balls in calibrated camera images (attention-controlled stereo)");
  cmd->add_option("--rig", a->rig, "rig file: OpenCV YAML with cameras (docs/outputs.md)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--cam", a->cams,
                  "NAME=PATH per camera: image folder with times.csv, video file, cam:N (device N), or "
                  "gst:PIPELINE, a GStreamer pipeline ending in appsink, e.g. 'gst:v4l2src device=/dev/video0 ! "
                  "videoconvert ! video/x-raw,format=GRAY8 ! appsink drop=true max-buffers=1' (live frames are "
                  "stamped on the steady clock at grab; docs/stereo.md)")
      ->required();
  cmd->add_option("--impacts", a->impacts, "impacts CSV: t_s[,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s]")->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "tracks CSV: t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,sigma_m")->required();
  cmd->add_option("--fields", a->fields, "per-field statistics CSV (default: OUT with .fields.csv)");
  cmd->add_option("--windows", a->windows, "every window of every field, CSV");
  cmd->add_option("--points", a->raw, "per field and ball: prediction, estimate and raw triangulation, CSV");
  cmd->add_option("--rate", a->rate_hz, "output rate, Hz")->check(CLI::Range(1.0, 10000.0))->capture_default_str();
  cmd->add_option("--latency", a->latency_s, "processing latency, s (default: one field period)");
  cmd->add_option("--exposure", a->exposure_s, "exposure time, s, for the motion blur (image times are mid-exposure)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--tolerance", a->tolerance_s, "cameras' frames within this are one field, s")->capture_default_str();
  cmd->add_option("--balls", a->balls, "balls expected (0: unknown; searches while fewer are tracked)");
  cmd->add_option("--threshold", a->threshold, "grey level of ball pixels")->check(CLI::Range(1, 255))->capture_default_str();
  cmd->add_option("--support-threshold", a->support_threshold,
                  "grey level just above the background noise: the centroid is extrapolated from it and "
                  "--threshold to the background (0: the binary centroid at --threshold)")
      ->check(CLI::Range(0, 255))
      ->capture_default_str();
  cmd->add_option("--centroid-sigma", a->centroid_sigma_px,
                  "centroid error at full resolution beyond quantisation, 1-sigma, px")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--ball-radius", a->ball_radius_m, "ball radius, m")->capture_default_str();
  cmd->add_option("--drag", a->drag_per_m, "quadratic air drag k, 1/m (a = -k|v|v)")->capture_default_str();
  cmd->add_option("--accel-noise", a->accel_sigma_m_s2, "unmodelled acceleration, 1-sigma, m/s^2 (spin, drag error)")->capture_default_str();
  cmd->add_option("--restitution", a->restitution, "ball-paddle restitution for impacts with the paddle's state")->capture_default_str();
  cmd->add_option("--restitution-sigma", a->restitution_sigma, "uncertainty of the restitution, 1-sigma")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--impact-velocity-sigma", a->impact_velocity_sigma_m_s,
                  "velocity error a reported impact leaves beyond the restitution's, 1-sigma, m/s")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--manoeuvre-sigma", a->manoeuvre_sigma_m_s,
                  "velocity widening of the retry when one camera's centroid fails the gate and another's "
                  "passes, 1-sigma, m/s (0: no retry)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--no-impact-detection", a->no_impact_detection, "trust the impacts file alone");
  cmd->add_flag("--no-held-mode", a->no_held_mode,
                "balls only fly (a bat-juggling robot's): no hand model in the observer");
  cmd->add_flag("--no-impact-learning", a->no_impact_learning,
                "apply reported impacts with the configured law only (no restitution and residual learnt "
                "from the flights after them)");
  cmd->add_option("--held-jerk", a->held_jerk_sigma_m_s3,
                  "hand model: white jerk of a held ball's constant-acceleration model, 1-sigma over 1 s, m/s^3 "
                  "(0: the random-acceleration model)");
  cmd->add_option("--held-accel-noise", a->held_accel_sigma_m_s2,
                  "hand model: white acceleration of a held ball, 1-sigma over 1 s, m/s^2 (the random-acceleration "
                  "model)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--mean-flight", a->mean_flight_s, "hand model: mean time a ball flies before a hand takes it, s")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--mean-held", a->mean_held_s, "hand model: mean time a ball stays in a hand, s")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-wide-look", a->no_wide_look,
                "size windows for the whole mixture, hand model included, from the start (no narrow window first)");
  cmd->add_flag("--no-quiet-mode", a->no_quiet_mode,
                "one flight model: no low-noise quiet flight mode beside the ordinary one");
  cmd->add_option("--quiet-accel-noise", a->quiet_accel_sigma_m_s2,
                  "unmodelled acceleration of the quiet flight mode, 1-sigma over 1 s, m/s^2")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-sphere-centroid", a->no_sphere_centroid,
                "take the centroids for the centre's projection (no correction for the sphere's perspective image)");
  cmd->add_flag("--quiet", a->quiet, "no summary");
  cmd->callback([a] {
    if (const int rc = run_stereo_command(*a); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_stereo);
}  // namespace vigil::cli
