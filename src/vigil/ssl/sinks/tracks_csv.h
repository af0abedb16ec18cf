// CSV outputs of a replay, SI units. Columns (docs/outputs.md):
//  balls : output,t_s,camera_id,frame_number,ball_present,track_id,x_m,y_m,z_m,
//          vx_m_s,vy_m_s,sigma_x_m,sigma_y_m,visibility,score,candidates,robots,kick
//          one row per output (the primary ball; ball_present 0 when none).
//  robots: output,t_s,team,robot_id,x_m,y_m,orientation_rad,vx_m_s,vy_m_s,
//          omega_rad_s,sigma_xy_m,visibility
//          one row per robot per output.
#pragma once

#include "vigil/core/output_file.h"
#include "vigil/ssl/world/world_state.h"

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

namespace vigil {

class TracksCsvWriter {
 public:
  /// Either path may be empty (that file is not written). Throws
  /// std::runtime_error naming the path when a file cannot be created.
  /// Each file appears at its path when the writer is destroyed normally
  /// (OutputFile); while an exception unwinds, the old file is kept.
  TracksCsvWriter(const std::string& balls_path, const std::string& robots_path);
  ~TracksCsvWriter();
  TracksCsvWriter(const TracksCsvWriter&) = delete;
  TracksCsvWriter& operator=(const TracksCsvWriter&) = delete;

  void write(std::uint64_t output, int camera_id, std::uint32_t frame_number, const WorldState& world);

 private:
  std::optional<OutputFile> balls_file_, robots_file_;
  std::FILE* balls_ = nullptr;
  std::FILE* robots_ = nullptr;
};

}  // namespace vigil
