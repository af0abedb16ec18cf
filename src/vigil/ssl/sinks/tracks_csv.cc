#include "vigil/ssl/sinks/tracks_csv.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace vigil {
namespace {
std::FILE* open_csv(const std::string& path, std::optional<OutputFile>& file, const char* header) {
  if (path.empty()) return nullptr;
  file.emplace(path);
  std::FILE* f = std::fopen(file->temp_path().c_str(), "w");
  if (!f) throw std::runtime_error("cannot create " + path + ": " + std::strerror(errno));
  std::fputs(header, f);
  return f;
}

// A file that did not close whole (a full disk) is not moved into place.
void close_csv(std::FILE* f, std::optional<OutputFile>& file) {
  if (f == nullptr) return;
  if (std::fclose(f) != 0) file->discard();
}
}  // namespace

TracksCsvWriter::TracksCsvWriter(const std::string& balls_path, const std::string& robots_path) {
  balls_ = open_csv(balls_path, balls_file_,
                    "output,t_s,camera_id,frame_number,ball_present,track_id,x_m,y_m,z_m,vx_m_s,vy_m_s,"
                    "sigma_x_m,sigma_y_m,visibility,score,candidates,robots,kick\n");
  robots_ = open_csv(robots_path, robots_file_,
                     "output,t_s,team,robot_id,x_m,y_m,orientation_rad,vx_m_s,vy_m_s,omega_rad_s,sigma_xy_m,"
                     "visibility\n");
}

TracksCsvWriter::~TracksCsvWriter() {
  close_csv(balls_, balls_file_);
  close_csv(robots_, robots_file_);
}

void TracksCsvWriter::write(std::uint64_t output, int camera_id, std::uint32_t frame_number, const WorldState& w) {
  if (balls_) {
    if (w.balls.empty()) {
      std::fprintf(balls_, "%llu,%.6f,%d,%u,0,,,,,,,,,,,0,%zu,%d\n", static_cast<unsigned long long>(output), w.t_s,
                   camera_id, frame_number, w.robots.size(), w.kick ? 1 : 0);
    } else {
      const BallEstimate& b = w.balls.front();
      std::fprintf(balls_, "%llu,%.6f,%d,%u,1,%u,%.5f,%.5f,%.5f,%.4f,%.4f,%.5f,%.5f,%.3f,%.3f,%zu,%zu,%d\n",
                   static_cast<unsigned long long>(output), w.t_s, camera_id, frame_number, b.track_id, b.p_F_m.x(),
                   b.p_F_m.y(), b.p_F_m.z(), b.v_F_m_s.x(), b.v_F_m_s.y(), std::sqrt(b.covariance(0, 0)),
                   std::sqrt(b.covariance(1, 1)), b.visibility, b.score, w.balls.size(), w.robots.size(),
                   w.kick ? 1 : 0);
    }
  }
  if (robots_) {
    for (const RobotEstimate& r : w.robots) {
      std::fprintf(robots_, "%llu,%.6f,%s,%d,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.5f,%.3f\n",
                   static_cast<unsigned long long>(output), w.t_s, r.team == Team::kYellow ? "yellow" : "blue", r.id,
                   r.p_F_m.x(), r.p_F_m.y(), r.orientation_rad, r.v_F_m_s.x(), r.v_F_m_s.y(), r.omega_rad_s,
                   std::sqrt(0.5 * (r.pose_covariance(0, 0) + r.pose_covariance(1, 1))), r.visibility);
    }
  }
}

}  // namespace vigil
