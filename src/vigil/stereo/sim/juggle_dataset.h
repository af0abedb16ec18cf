// Writes a juggling scenario as a stereo image dataset with its truth:
//
//   DIR/rig.yaml              the cameras (stereo/sources/rig_file.h)
//   DIR/<camera>/000000.png   one image per field, and times.csv "frame,t_s"
//   DIR/truth.csv             t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,in_flight
//                             at every field time
//   DIR/truth_1khz.csv        the same at 1 kHz (the robot rate tau_r), for
//                             scoring the sensor's 1 kHz output
//   DIR/impacts.csv           t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,ball_id:
//                             the paddle's contact point and velocity at each
//                             impact (the impact model is in juggle_scenario.h)
//   DIR/events.csv            t_s,ball_id,kind,hand,x_m,...,vz_m_s: impacts,
//                             throws and catches, with the ball's state after
//   DIR/pixels.csv            frame,t_s,camera,ball_id,u_px,v_px,radius_px,
//                             in_view,occluded,merged: where each ball's centre
//                             projects in each camera at each field time
//   DIR/meta.yaml             what produced it
//
// Times: field k is stamped t_k = k / fps, the middle of its exposure
// [t_k - exposure/2, t_k + exposure/2], so that the centroid of a blurred
// ball is the ball at t_k. Rows are written only for balls the truth knows
// (a ball lost by motion capture has none). Same inputs, same seed: the same
// bytes.
#pragma once

#include "vigil/stereo/sim/ball_renderer.h"
#include "vigil/stereo/sim/juggle_scenario.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace vigil::sim {

struct JuggleDatasetOptions {
  double fps = 60.0;         // the paper's field rate
  /// A shuttered machine-vision camera under halogen light: 4 ms blurs a
  /// 7 m/s ball by 2.8 cm, about 40 % of its diameter.
  double exposure_s = 0.004;
  std::string ext = ".png";  // or ".pgm"
  double dense_truth_hz = 1000.0;
  /// Render the cameras of one field concurrently (each camera's images and
  /// noise are independent, so the output does not change).
  bool parallel_cameras = true;
  /// Extra key: value lines for meta.yaml (seed, options...).
  std::vector<std::pair<std::string, std::string>> meta;
};

struct JuggleDatasetSummary {
  std::int64_t fields = 0;  // per camera
  int cameras = 0;
  std::int64_t impacts = 0;      // written, t in [0, duration]
  std::int64_t hand_events = 0;  // written
  std::int64_t out_of_view = 0;  // (field, camera, ball) with the ball present but its centre outside the image
  std::int64_t occluded = 0;     // (field, camera, ball) partly hidden by a nearer ball
  std::string error;             // empty when everything was written
  bool ok() const { return error.empty(); }
};

/// Renders and writes the dataset into dir (created). progress(fraction) is
/// called after every field when set.
JuggleDatasetSummary write_juggle_dataset(const std::filesystem::path& dir, const JuggleScenario& scene,
                                          BallRenderer& renderer, const JuggleDatasetOptions& options,
                                          const std::function<void(double)>& progress = {});

}  // namespace vigil::sim
