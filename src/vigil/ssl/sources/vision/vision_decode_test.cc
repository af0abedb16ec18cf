#include "vigil/ssl/sources/vision/vision_decode.h"

#include "vigil/ssl/sources/log/log_samples.h"

#include <gtest/gtest.h>

namespace vigil::ssl {
namespace {

TEST(VisionDecode, DecodesWhatWasEncoded) {
  std::mt19937 rng(2);
  const auto packet = log::samples::detection_packet(2, 17, 3.25, 8, 3, rng);
  SSL_WrapperPacket out;
  ASSERT_TRUE(decode_wrapper(packet.SerializeAsString(), out));
  EXPECT_EQ(out.detection().camera_id(), 2u);
  EXPECT_EQ(out.detection().frame_number(), 17u);
  EXPECT_EQ(out.detection().balls_size(), 3);
  EXPECT_EQ(out.detection().robots_blue_size(), 8);

  RoboCup2014Legacy::Geometry::SSL_WrapperPacket legacy;
  ASSERT_TRUE(decode_legacy_wrapper(log::samples::legacy_packet(rng).SerializeAsString(), legacy));
  EXPECT_EQ(legacy.geometry().field().field_length(), 6050);

  vigil::tracked::TrackerWrapperPacket tracked;
  ASSERT_TRUE(decode_tracker_wrapper(log::samples::tracker_packet(9, 1.0).SerializeAsString(), tracked));
  EXPECT_EQ(tracked.tracked_frame().frame_number(), 9u);
}

TEST(VisionDecode, RejectsBadBytesAndMissingRequiredFields) {
  SSL_WrapperPacket out;
  EXPECT_FALSE(decode_wrapper("\xff\xff\xff", out));
  SSL_WrapperPacket incomplete;
  incomplete.mutable_detection()->set_frame_number(1);  // t_capture, t_sent, camera_id missing
  EXPECT_FALSE(decode_wrapper(incomplete.SerializePartialAsString(), out));
  EXPECT_TRUE(decode_wrapper("", out)) << "an empty wrapper is a valid (empty) message";
  vigil::tracked::TrackerWrapperPacket tracked;
  EXPECT_FALSE(decode_tracker_wrapper("", tracked)) << "uuid is required";
}

}  // namespace
}  // namespace vigil::ssl
