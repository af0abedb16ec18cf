#include "vigil/stereo/sim/juggle_dataset.h"

#include "vigil/stereo/sources/image_sequence.h"
#include "vigil/stereo/sources/rig_file.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <future>
#include <memory>
#include <system_error>

namespace vigil::sim {
namespace {

namespace fs = std::filesystem;

// A CSV file written with fixed formats, so that the same numbers give the
// same bytes.
class Csv {
 public:
  Csv(const fs::path& path, const std::string& header) : path_(path) {
    f_ = std::fopen(path.string().c_str(), "wb");
    if (!f_) {
      error_ = fmt::format("{}: cannot create ({})", path.string(), std::strerror(errno));
      return;
    }
    line(header);
  }
  ~Csv() {
    if (f_) std::fclose(f_);
  }
  Csv(const Csv&) = delete;
  Csv& operator=(const Csv&) = delete;
  void line(const std::string& s) {
    if (!f_) return;
    if (std::fwrite(s.data(), 1, s.size(), f_) != s.size() || std::fputc('\n', f_) == EOF)
      if (error_.empty()) error_ = fmt::format("{}: write failed ({})", path_.string(), std::strerror(errno));
  }
  std::string close() {
    if (f_ && std::fclose(f_) != 0 && error_.empty())
      error_ = fmt::format("{}: close failed ({})", path_.string(), std::strerror(errno));
    f_ = nullptr;
    return error_;
  }
  const std::string& error() const { return error_; }

 private:
  fs::path path_;
  std::FILE* f_ = nullptr;
  std::string error_;
};

std::string vec(const Eigen::Vector3d& v) { return fmt::format("{:.6f},{:.6f},{:.6f}", v.x(), v.y(), v.z()); }

void truth_rows(Csv& csv, const JuggleScenario& scene, double t) {
  for (int b = 0; b < scene.balls(); ++b) {
    const BallState s = scene.state(b, t);
    if (!s.present) continue;
    csv.line(fmt::format("{:.6f},{},{},{},{}", t, b, vec(s.p_WB), vec(s.v_WB), s.in_flight ? 1 : 0));
  }
}

}  // namespace

JuggleDatasetSummary write_juggle_dataset(const fs::path& dir, const JuggleScenario& scene, BallRenderer& renderer,
                                          const JuggleDatasetOptions& o, const std::function<void(double)>& progress) {
  JuggleDatasetSummary sum;
  if (!(o.fps > 0.0 && o.fps <= 10000.0)) {
    sum.error = fmt::format("write_juggle_dataset: fps {} is outside (0, 10000]", o.fps);
    return sum;
  }
  if (!(o.exposure_s >= 0.0 && o.exposure_s <= 1.0 / o.fps)) {
    sum.error = fmt::format("write_juggle_dataset: exposure {} s is outside [0, 1/fps = {:.6f} s]", o.exposure_s, 1.0 / o.fps);
    return sum;
  }
  if (o.ext != ".png" && o.ext != ".pgm") {
    sum.error = fmt::format("write_juggle_dataset: image extension '{}' is neither .png nor .pgm", o.ext);
    return sum;
  }
  if (!(o.dense_truth_hz > 0.0 && o.dense_truth_hz <= 1e5)) {
    sum.error = fmt::format("write_juggle_dataset: dense truth rate {} Hz is outside (0, 1e5]", o.dense_truth_hz);
    return sum;
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    sum.error = fmt::format("{}: cannot create the folder ({})", dir.string(), ec.message());
    return sum;
  }
  const CameraRig& rig = renderer.rig();
  sum.cameras = rig.size();
  if (std::string e = write_rig_file(dir / "rig.yaml", rig); !e.empty()) {
    sum.error = e;
    return sum;
  }

  // Everything that does not need images first: it is cheap and tells the
  // user at once whether the folder takes files.
  {
    Csv meta(dir / "meta.yaml", fmt::format("scenario: {}", scene.name()));
    meta.line(fmt::format("balls: {}", scene.balls()));
    meta.line(fmt::format("duration_s: {:.6f}", scene.duration_s()));
    meta.line(fmt::format("ball_radius_m: {:.6f}", scene.ball_radius_m()));
    meta.line(fmt::format("fps: {:.6f}", o.fps));
    meta.line(fmt::format("exposure_s: {:.6f}", o.exposure_s));
    meta.line("field_time: middle of the exposure");
    meta.line(fmt::format("image_ext: {}", o.ext));
    for (const auto& [k, v] : o.meta) meta.line(fmt::format("{}: {}", k, v));
    if (std::string e = meta.close(); !e.empty()) {
      sum.error = e;
      return sum;
    }
  }
  {
    Csv impacts(dir / "impacts.csv", "t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,ball_id");
    Csv events(dir / "events.csv", "t_s,ball_id,kind,hand,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s");
    struct Row {
      double t;
      std::string text;
    };
    std::vector<Row> rows;
    for (const PaddleImpact& im : scene.impacts()) {
      if (im.t_s < 0.0 || im.t_s > scene.duration_s()) continue;
      impacts.line(fmt::format("{:.6f},{},{},{}", im.t_s, vec(im.p_WP), vec(im.v_WP), im.ball));
      rows.push_back({im.t_s, fmt::format("{:.6f},{},impact,-1,{},{}", im.t_s, im.ball, vec(im.p_WB), vec(im.v_WB_after))});
      ++sum.impacts;
    }
    for (const HandEvent& ev : scene.hand_events()) {
      if (ev.t_s < 0.0 || ev.t_s > scene.duration_s()) continue;
      rows.push_back({ev.t_s, fmt::format("{:.6f},{},{},{},{},{}", ev.t_s, ev.ball, to_string(ev.kind), ev.hand,
                                          vec(ev.p_WB), vec(ev.v_WB))});
      ++sum.hand_events;
    }
    std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.t < b.t; });
    for (const Row& r : rows) events.line(r.text);
    Csv dense(dir / "truth_1khz.csv", "t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,in_flight");
    const auto n_dense = static_cast<std::int64_t>(std::floor(scene.duration_s() * o.dense_truth_hz + 1e-9));
    for (std::int64_t j = 0; j <= n_dense; ++j) truth_rows(dense, scene, static_cast<double>(j) / o.dense_truth_hz);
    for (Csv* c : {&impacts, &events, &dense})
      if (std::string e = c->close(); !e.empty()) {
        sum.error = e;
        return sum;
      }
  }

  Csv truth(dir / "truth.csv", "t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,in_flight");
  Csv pixels(dir / "pixels.csv", "frame,t_s,camera,ball_id,u_px,v_px,radius_px,in_view,occluded,merged");
  std::vector<std::unique_ptr<ImageSequenceWriter>> writers;
  for (const PinholeCamera& cam : rig.cameras()) writers.push_back(std::make_unique<ImageSequenceWriter>(dir / cam.name, o.ext));
  std::vector<cv::Mat> images(rig.size());
  const auto fields = static_cast<std::int64_t>(std::floor(scene.duration_s() * o.fps + 1e-9));
  for (std::int64_t k = 0; k < fields; ++k) {
    const double t = static_cast<double>(k) / o.fps;
    const double t0 = t - 0.5 * o.exposure_s;
    // Render and write one camera; returns an error message.
    auto one_camera = [&](int c) -> std::string {
      renderer.render(scene, c, k, t0, o.exposure_s, images[c]);
      return writers[c]->write(images[c], t);
    };
    std::vector<std::string> errors(rig.size());
    if (o.parallel_cameras && rig.size() > 1) {
      std::vector<std::future<std::string>> jobs;
      for (int c = 1; c < rig.size(); ++c) jobs.push_back(std::async(std::launch::async, one_camera, c));
      errors[0] = one_camera(0);
      for (int c = 1; c < rig.size(); ++c) errors[c] = jobs[c - 1].get();
    } else {
      for (int c = 0; c < rig.size(); ++c) errors[c] = one_camera(c);
    }
    for (int c = 0; c < rig.size(); ++c)
      if (!errors[c].empty()) {
        sum.error = fmt::format("camera {} field {}: {}", rig.camera(c).name, k, errors[c]);
        return sum;
      }
    truth_rows(truth, scene, t);
    for (int c = 0; c < rig.size(); ++c) {
      for (const BallProjection& p : renderer.project(scene, c, t)) {
        if (!p.present) continue;
        pixels.line(fmt::format("{},{:.6f},{},{},{:.4f},{:.4f},{:.4f},{},{},{}", k, t, c, p.ball, p.pixel.x(), p.pixel.y(),
                                p.radius_px, p.in_view ? 1 : 0, p.occluded ? 1 : 0, p.merged ? 1 : 0));
        if (!p.in_view) ++sum.out_of_view;
        if (p.occluded) ++sum.occluded;
      }
    }
    ++sum.fields;
    if (progress) progress(static_cast<double>(k + 1) / fields);
  }
  for (Csv* c : {&truth, &pixels})
    if (std::string e = c->close(); !e.empty()) {
      sum.error = e;
      return sum;
    }
  return sum;
}

}  // namespace vigil::sim
