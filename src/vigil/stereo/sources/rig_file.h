#pragma once
// Rig files: OpenCV FileStorage YAML with a sequence `cameras`, each a map
// with name, width, height, K (3x3), D (1x5: k1 k2 p1 p2 k3), R (3x3) and
// t (3x1, metres), x_cam = R * x_world + t, world z up.

#include <filesystem>
#include <string>

#include "vigil/stereo/cameras/camera_rig.h"

namespace vigil {

struct RigFileResult {
  CameraRig rig;
  std::string error;  // empty when the file was read completely
  bool ok() const { return error.empty(); }
};

// Reads a rig file. Any problem (missing file, missing key, wrong matrix
// shape, non-finite number, R not a rotation, duplicate names) is an error
// that names the camera and the key.
RigFileResult read_rig_file(const std::filesystem::path& path);

// Writes a rig file that read_rig_file reads back exactly (doubles in full).
// Returns an error message, empty on success.
std::string write_rig_file(const std::filesystem::path& path, const CameraRig& rig);

}  // namespace vigil
