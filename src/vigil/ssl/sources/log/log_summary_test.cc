#include "vigil/ssl/sources/log/log_summary.h"

#include "vigil/ssl/sources/log/log_samples.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>

namespace vigil::log {
namespace {

TEST(LogSummary, GeneratedCapture) {
  // 300 steps of 4 cameras at 60 Hz, geometry in every camera's packet at
  // steps 0, 120 and 240.
  auto records = samples::capture_records(300, 4, 3);
  records.push_back({records.back().receive_time_ns + 1, 4, "\xff\xff not a wrapper"});
  records.push_back({records.back().receive_time_ns + 1, 5, samples::tracker_packet(1, 5.0).SerializeAsString()});
  records.push_back({records.back().receive_time_ns + 1, 3, "referee"});
  const auto path = testing::temp_file("log_summary", "capture.log");
  samples::write_records(path, records, {.write_index = true});

  const LogSummary s = summarize_log(path);
  EXPECT_FALSE(s.problem);
  EXPECT_FALSE(s.compressed);
  EXPECT_EQ(s.records, 1200u + 3 + 1);
  EXPECT_EQ(s.records_per_type[4], 1201u);
  EXPECT_EQ(s.records_per_type[5], 1u);
  EXPECT_EQ(s.records_per_type[3], 1u);
  EXPECT_EQ(s.records_per_type[6], 1u);
  EXPECT_EQ(s.detection_packets, 1200u);
  EXPECT_EQ(s.tracked_frames, 1u);
  EXPECT_EQ(s.undecodable, 1u);
  std::uint64_t garbage_at = kFileHeaderSize;
  for (std::size_t i = 0; i < 1200; ++i) garbage_at += kRecordHeaderSize + records[i].payload.size();
  EXPECT_EQ(s.first_undecodable_offset, garbage_at);
  ASSERT_EQ(s.cameras.size(), 4u);
  for (const auto& [id, c] : s.cameras) {
    SCOPED_TRACE(id);
    EXPECT_EQ(c.packets, 300u);
    EXPECT_EQ(c.first_frame, 0u);
    EXPECT_EQ(c.last_frame, 299u);
    EXPECT_EQ(c.frame_gaps, 0u);
    EXPECT_NEAR(c.median_frame_interval_s, 1.0 / 60, 1e-6);
    EXPECT_NEAR(c.frame_rate_hz(), 60.0, 0.01);
  }
  ASSERT_TRUE(s.t_capture_min_s);
  EXPECT_DOUBLE_EQ(*s.t_capture_min_s, 0.0);
  EXPECT_DOUBLE_EQ(*s.t_capture_max_s, 299.0 / 60);
  EXPECT_EQ(*s.receive_first_ns, records.front().receive_time_ns) << "the index's time 0 is left out";
  EXPECT_EQ(*s.receive_last_ns, records.back().receive_time_ns);
  EXPECT_EQ(s.geometry.packets, 3u * 4);
  EXPECT_EQ(s.geometry.calibrations, 3u * 4 * 4);
  EXPECT_EQ(s.geometry.calibrated_cameras, (std::vector<std::uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(s.geometry.ball_models(), 2);
  EXPECT_DOUBLE_EQ(s.geometry.straight_two_phase->acc_slide_m_s2, -3.0);
  EXPECT_DOUBLE_EQ(s.geometry.chip_fixed_loss->damping_z, 0.47);
  EXPECT_EQ(s.index_entries, records.size());
  EXPECT_EQ(s.index_status, "");
}

TEST(LogSummary, FrameGapsAndMedianIgnoreOutliers) {
  std::mt19937 rng(1);
  std::vector<samples::Record> records;
  // Camera 5 at 100 Hz, frame 3 missing (a 20 ms step), one repeated frame.
  const std::vector<std::pair<std::uint32_t, double>> frames = {{0, 0.00}, {1, 0.01}, {2, 0.02}, {4, 0.04},
                                                                {4, 0.04}, {5, 0.05}, {6, 0.06}};
  for (const auto& [frame, t] : frames) {
    records.push_back({1, 4, samples::detection_packet(5, frame, t, 1, 1, rng).SerializeAsString()});
  }
  const auto path = testing::temp_file("log_summary", "gaps.log.gz");
  samples::write_records(path, records);
  const LogSummary s = summarize_log(path);
  EXPECT_TRUE(s.compressed);
  EXPECT_EQ(s.index_status, "compressed");
  ASSERT_EQ(s.cameras.count(5), 1u);
  const CameraSummary& c = s.cameras.at(5);
  EXPECT_EQ(c.packets, 7u);
  EXPECT_EQ(c.frame_gaps, 1u);
  EXPECT_NEAR(c.frame_rate_hz(), 100.0, 0.1);
}

TEST(LogSummary, ProblemIsKept) {
  const auto path = testing::temp_file("log_summary", "cut.log");
  samples::write_records(path, samples::every_type_records());
  std::string bytes = samples::file_bytes(path);
  bytes.resize(bytes.size() - 3);
  samples::write_file_bytes(path, bytes);
  const LogSummary s = summarize_log(path);
  ASSERT_TRUE(s.problem);
  EXPECT_EQ(s.records, samples::every_type_records().size() - 1);
  EXPECT_NE(s.problem->message.find("bytes announced, file ends after"), std::string::npos);
}

// The real grSim captures agree with what the recorder wrote beside them.
class GrsimCapture : public ::testing::TestWithParam<std::string> {};

TEST_P(GrsimCapture, MatchesItsMetadata) {
  const std::string log_name = "grsim/" + GetParam() + ".log";
  const std::string meta_name = "grsim/" + GetParam() + ".meta.json";
  VIGIL_REQUIRE_SHARED(log_path, log_name);
  VIGIL_REQUIRE_SHARED(meta_path, meta_name);
  std::ifstream meta_in(meta_path);
  const auto meta = nlohmann::json::parse(meta_in);

  const LogSummary s = summarize_log(log_path.string());
  EXPECT_FALSE(s.problem) << s.problem->message;
  EXPECT_EQ(s.undecodable, 0u);
  EXPECT_EQ(s.detection_packets, meta.at("vision_packets").get<std::uint64_t>());
  EXPECT_EQ(s.geometry.packets, meta.at("geometry_packets").get<std::uint64_t>());
  const auto& per_camera = meta.at("packets_per_camera");
  ASSERT_EQ(s.cameras.size(), per_camera.size());
  std::vector<std::uint32_t> camera_ids;
  for (const auto& [id_text, packets] : per_camera.items()) {
    const auto id = static_cast<std::uint32_t>(std::stoul(id_text));
    camera_ids.push_back(id);
    SCOPED_TRACE("camera " + id_text);
    ASSERT_EQ(s.cameras.count(id), 1u);
    const CameraSummary& c = s.cameras.at(id);
    EXPECT_EQ(c.packets, packets.get<std::uint64_t>());
    EXPECT_EQ(c.first_frame, meta.at("first_frame").get<std::uint32_t>());
    EXPECT_EQ(c.last_frame, meta.at("last_frame").get<std::uint32_t>());
    EXPECT_EQ(c.frame_gaps, meta.at("frame_gaps").get<std::uint64_t>());
    EXPECT_GE(c.frame_rate_hz(), 59.0);
    EXPECT_LE(c.frame_rate_hz(), 60.5);
  }
  std::sort(camera_ids.begin(), camera_ids.end());
  EXPECT_EQ(s.geometry.calibrated_cameras, camera_ids);
  EXPECT_NEAR(*s.t_capture_min_s, meta.at("t_capture_first_s").get<double>(), 1e-9);
  EXPECT_NEAR(*s.t_capture_max_s, meta.at("t_capture_last_s").get<double>(), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Shared, GrsimCapture,
                         ::testing::Values("passes", "chips_proj", "chips_noproj", "vanish_b05", "clean"));

}  // namespace
}  // namespace vigil::log
