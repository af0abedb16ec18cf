#pragma once
// CSV outputs of the juggling sensor (columns in docs/outputs.md):
//   tracks   t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,sigma_m
//            one row per ball per output instant (1 kHz by default)
//   fields   per field: pixels examined, windows and their verdicts, events
//   windows  per field, track and camera: the window, its verdict, centroid
//   points   per field and track: prediction, estimate, raw triangulation
// Each file is written as it goes, to a temporary beside it that close()
// renames into place.

#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vigil/core/output_file.h"
#include "vigil/stereo/world/stereo_tracker.h"

namespace vigil {

class StereoCsvWriter {
 public:
  /// Empty paths are not written. Throws std::runtime_error naming the path
  /// when a file cannot be created. The files appear, whole, at close() (or
  /// when the writer is destroyed other than by an exception).
  StereoCsvWriter(const std::filesystem::path& tracks, const std::filesystem::path& fields,
                  const std::filesystem::path& windows, const std::filesystem::path& raw);
  ~StereoCsvWriter();
  StereoCsvWriter(const StereoCsvWriter&) = delete;
  StereoCsvWriter& operator=(const StereoCsvWriter&) = delete;

  void write_tracks(double t_s, std::span<const StereoBallEstimate> balls);
  void write_field(const FieldReport& report);
  void close();
  /// Closes without moving anything into place: the old files stay.
  void discard();

 private:
  std::FILE* tracks_ = nullptr;
  std::FILE* fields_ = nullptr;
  std::FILE* windows_ = nullptr;
  std::FILE* raw_ = nullptr;
  std::vector<std::unique_ptr<OutputFile>> outputs_;
  std::FILE* open_csv(const std::filesystem::path& path, const char* header);
};

}  // namespace vigil
