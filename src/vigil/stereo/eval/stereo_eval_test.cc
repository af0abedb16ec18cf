#include "vigil/stereo/eval/stereo_eval.h"

#include <gtest/gtest.h>

#include <fstream>

#include "vigil/stereo/sim/juggle_rig.h"
#include "vigil/core/testing/shared_data.h"

namespace vigil {
namespace {

// Two balls 10 cm apart, one track. The track follows ball 1; ball 0 has no
// track of its own (in a hand with the other, or not yet acquired). At each
// field the track's point is ball 1's: scoring it for ball 0 as well, as
// its nearest point within the match radius, charged ball 1's measurement
// to ball 0 as a 10 cm error, in the raw triangulation and the estimate
// alike.
TEST(StereoEval, ATrackPointIsScoredForOneBallOnly) {
  const auto dir = testing::temp_dir("stereo_eval_one_ball");
  const Eigen::Vector3d ball0(0.0, 0.0, 0.9), ball1(0.1, 0.0, 0.9);
  {
    std::ofstream truth(dir / "truth.csv");
    truth << "t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s\n";
    for (int k = 0; k <= 100; ++k) {
      truth << k * 1e-3 << ",0," << ball0.x() << "," << ball0.y() << "," << ball0.z() << ",0,0,0\n";
      truth << k * 1e-3 << ",1," << ball1.x() << "," << ball1.y() << "," << ball1.z() << ",0,0,0\n";
    }
    std::ofstream tracks(dir / "tracks.csv");
    tracks << "t_s,ball_id,x_m,y_m,z_m\n";
    for (int k = 0; k <= 100; ++k) tracks << k * 1e-3 << ",7," << ball1.x() + 0.001 << ",0,0.9\n";
    std::ofstream points(dir / "points.csv");
    points << "t_s,track_id,confirmed,cameras,pred_x_m,pred_y_m,pred_z_m,x_m,y_m,z_m,raw_x_m,raw_y_m,raw_z_m\n";
    for (int k = 0; k <= 100; k += 10)
      points << k * 1e-3 << ",7,1,2," << ball1.x() + 0.003 << ",0,0.9," << ball1.x() + 0.001 << ",0,0.9,"
             << ball1.x() + 0.002 << ",0,0.9\n";
  }
  const StereoEvalResult r = evaluate_stereo(sim::make_juggle_rig(), dir / "truth.csv", dir / "tracks.csv",
                                             dir / "points.csv", StereoEvalOptions{});
  ASSERT_EQ(r.estimate_in_view.n, 11u);
  ASSERT_EQ(r.raw_in_view.n, 11u);
  EXPECT_NEAR(r.estimate_in_view.rmse, 0.001, 1e-9);
  EXPECT_NEAR(r.raw_in_view.rmse, 0.002, 1e-9);
  EXPECT_NEAR(r.prediction_in_view.rmse, 0.003, 1e-9);
  EXPECT_NEAR(r.estimate_over_raw(), 0.5, 1e-6);
  // The 1 kHz outputs: ball 1 followed throughout, ball 0 never.
  EXPECT_EQ(r.matched_in_view, 101);
  EXPECT_EQ(r.instants_in_view, 202);
  EXPECT_EQ(r.identity_swaps, 0);
}

}  // namespace
}  // namespace vigil
