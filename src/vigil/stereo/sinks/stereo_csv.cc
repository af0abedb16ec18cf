#include "vigil/stereo/sinks/stereo_csv.h"

#include <cerrno>
#include <cstring>
#include <exception>
#include <stdexcept>

namespace vigil {

// Each file is written to a temporary beside it and renamed into place by
// close() (core/output_file.h): a failed or interrupted run never leaves
// a truncated file where a good one was.
std::FILE* StereoCsvWriter::open_csv(const std::filesystem::path& path, const char* header) {
  if (path.empty()) return nullptr;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  auto& out = outputs_.emplace_back(std::make_unique<OutputFile>(path.string()));
  std::FILE* f = std::fopen(out->temp_path().c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(errno));
  std::fputs(header, f);
  return f;
}

StereoCsvWriter::StereoCsvWriter(const std::filesystem::path& tracks, const std::filesystem::path& fields,
                                 const std::filesystem::path& windows, const std::filesystem::path& raw) {
  tracks_ = open_csv(tracks, "t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,sigma_m\n");
  fields_ = open_csv(fields,
                     "t_s,window_pixels,search_pixels,windows,valid,empty,not_a_ball,truncated,"
                     "out_of_frame,gated_out,impacts_reported,impacts_detected,searched,acquired,"
                     "reacquired,lost,dropped,tracked\n");
  windows_ = open_csv(windows,
                      "t_s,track_id,camera,x0,y0,x1,y1,step,priority,predicted_in_frame,verdict,"
                      "pred_u_px,pred_v_px,u_px,v_px,pixels,used\n");
  // raw_* empty when fewer than two cameras measured.
  raw_ = open_csv(raw,
                  "t_s,track_id,confirmed,cameras,pred_x_m,pred_y_m,pred_z_m,x_m,y_m,z_m,raw_x_m,raw_y_m,"
                  "raw_z_m,held_p\n");
}

StereoCsvWriter::~StereoCsvWriter() {
  if (std::uncaught_exceptions() > 0) {  // a failed run: the old files stay
    for (std::FILE** f : {&tracks_, &fields_, &windows_, &raw_})
      if (*f) std::fclose(*f);
    for (auto& out : outputs_) out->discard();
    return;
  }
  try {
    close();
  } catch (const std::exception&) {
    for (auto& out : outputs_) out->discard();
  }
}

void StereoCsvWriter::discard() {
  for (std::FILE** f : {&tracks_, &fields_, &windows_, &raw_}) {
    if (*f) std::fclose(*f);
    *f = nullptr;
  }
  for (auto& out : outputs_) out->discard();
}

void StereoCsvWriter::close() {
  bool ok = true;
  for (std::FILE** f : {&tracks_, &fields_, &windows_, &raw_}) {
    if (*f && std::fclose(*f) != 0) ok = false;
    *f = nullptr;
  }
  if (!ok) {
    for (auto& out : outputs_) out->discard();
    throw std::runtime_error(std::string("cannot finish writing the stereo outputs: ") + std::strerror(errno));
  }
  for (auto& out : outputs_) out->commit();
}

void StereoCsvWriter::write_tracks(double t_s, std::span<const StereoBallEstimate> balls) {
  if (!tracks_) return;
  for (const StereoBallEstimate& b : balls) {
    std::fprintf(tracks_, "%.6f,%d,%.6f,%.6f,%.6f,%.5f,%.5f,%.5f,%.6f\n", t_s, b.id, b.position_m.x(),
                 b.position_m.y(), b.position_m.z(), b.velocity_m_s.x(), b.velocity_m_s.y(),
                 b.velocity_m_s.z(), b.sigma_m());
  }
}

void StereoCsvWriter::write_field(const FieldReport& r) {
  if (fields_) {
    std::fprintf(fields_, "%.6f,%ld,%ld,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d,%d\n", r.t_capture_s,
                 r.window_pixels, r.search_pixels, r.windows, r.valid, r.empty, r.not_a_ball, r.truncated,
                 r.out_of_frame, r.gated_out, r.impacts_reported, r.impacts_detected, r.searched,
                 r.acquired, r.reacquired, r.lost, r.dropped, r.tracked);
  }
  if (windows_) {
    for (const WindowRecord& w : r.window_records) {
      std::fprintf(windows_, "%.6f,%d,%d,%d,%d,%d,%d,%d,%d,%d,%s,%.3f,%.3f,%.3f,%.3f,%ld,%d\n", r.t_capture_s,
                   w.track_id, w.camera, w.window.rect.x0, w.window.rect.y0, w.window.rect.x1,
                   w.window.rect.y1, w.window.step, w.window.priority, w.window.predicted_in_frame ? 1 : 0,
                   to_string(w.verdict), w.predicted_px.x(), w.predicted_px.y(), w.centroid_px.x(),
                   w.centroid_px.y(), w.pixels_examined, w.used ? 1 : 0);
    }
  }
  if (raw_) {
    for (const FieldReport::TrackPoint& p : r.track_points) {
      std::fprintf(raw_, "%.6f,%d,%d,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,", r.t_capture_s, p.track_id,
                   p.confirmed ? 1 : 0, p.cameras_used, p.predicted_m.x(), p.predicted_m.y(), p.predicted_m.z(),
                   p.filtered_m.x(), p.filtered_m.y(), p.filtered_m.z());
      if (p.raw_m)
        std::fprintf(raw_, "%.6f,%.6f,%.6f,", p.raw_m->x(), p.raw_m->y(), p.raw_m->z());
      else
        std::fputs(",,,", raw_);
      std::fprintf(raw_, "%.4f\n", p.held_probability);
    }
  }
}

}  // namespace vigil
