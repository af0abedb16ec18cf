// Live sources through OpenCV's GStreamer backend: what a bad pipeline says,
// and that a live stream which ends ends the source cleanly. Skips (with
// the reason) where OpenCV has no GStreamer backend or the base plugins are
// missing; scripts/deps.sh installs them, so CI runs it.
#include "vigil/stereo/sources/live_camera_source.h"

#include <gtest/gtest.h>

#include <opencv2/videoio.hpp>

#include <chrono>
#include <thread>

namespace vigil {
namespace {

// Skips the calling test unless OpenCV can run a pipeline of
// gstreamer1.0-plugins-base's elements.
#define VIGIL_REQUIRE_GSTREAMER_BASE()                                                                       \
  do {                                                                                                       \
    if (!opencv_has_gstreamer()) GTEST_SKIP() << "this OpenCV has no GStreamer backend";                    \
    cv::VideoCapture probe("videotestsrc num-buffers=1 ! video/x-raw,format=GRAY8,width=16,height=16 ! appsink", \
                           cv::CAP_GSTREAMER);                                                               \
    if (!probe.isOpened())                                                                                   \
      GTEST_SKIP() << "GStreamer cannot run videotestsrc ! appsink (gstreamer1.0-plugins-base missing?)";     \
  } while (0)

TEST(LiveCameraSource, BadPipelinesAreExplained) {
  std::string error;
  EXPECT_FALSE(open_image_source("gst:", &error));
  EXPECT_EQ(error, "'gst:': expected gst:PIPELINE, a GStreamer pipeline ending in appsink");
  EXPECT_FALSE(open_image_source("gst:videotestsrc ! fakesink", &error));
  EXPECT_NE(error.find("the pipeline must end in appsink"), std::string::npos) << error;
  if (!opencv_has_gstreamer()) {
    EXPECT_FALSE(open_image_source("gst:videotestsrc ! appsink", &error));
    EXPECT_NE(error.find("this OpenCV has no GStreamer backend"), std::string::npos) << error;
    GTEST_SKIP() << "this OpenCV has no GStreamer backend; only its message was checked";
  }
  // An element no installation has, and a syntax error: no crash, a message
  // that names the pipeline and the elements to check.
  const std::string missing = "gst:vigilnosuchsrc ! video/x-raw,format=GRAY8 ! appsink";
  EXPECT_FALSE(open_image_source(missing, &error));
  EXPECT_NE(error.find(missing + ": OpenCV cannot open the GStreamer pipeline"), std::string::npos) << error;
  EXPECT_NE(error.find("vigilnosuchsrc"), std::string::npos) << error;
  EXPECT_FALSE(open_image_source("gst:videotestsrc ! ! appsink", &error));
  EXPECT_NE(error.find("cannot open the GStreamer pipeline"), std::string::npos) << error;
}

TEST(LiveCameraSource, CameraNumbersAreChecked) {
  std::string error;
  EXPECT_FALSE(open_live_source("cam:", &error));
  EXPECT_NE(error.find("expected cam:N"), std::string::npos) << error;
  EXPECT_FALSE(open_live_source("cam:1x", &error));
  EXPECT_NE(error.find("expected cam:N"), std::string::npos) << error;
  EXPECT_FALSE(open_live_source("left", &error));
  EXPECT_NE(error.find("not a live source"), std::string::npos) << error;
  EXPECT_TRUE(is_live_source("gst:videotestsrc ! appsink"));
  EXPECT_TRUE(is_live_source("cam:0"));
  EXPECT_FALSE(is_live_source("/data/left"));
}

TEST(LiveCameraSource, ALiveStreamThatEndsEndsTheSource) {
  VIGIL_REQUIRE_GSTREAMER_BASE();
  // 12 frames at 100 Hz from a live source, in colour (BGR) so that the
  // conversion to grey is exercised too.
  std::string error;
  const double t_open = live_clock_s();
  auto src = open_image_source(
      "gst:videotestsrc is-live=true num-buffers=12 pattern=white ! "
      "video/x-raw,format=BGR,width=64,height=48,framerate=100/1 ! appsink drop=true max-buffers=1",
      &error);
  ASSERT_TRUE(src) << error;
  std::vector<double> t;
  while (auto img = src->next()) {
    EXPECT_EQ(img->grey.type(), CV_8UC1);
    EXPECT_EQ(img->grey.cols, 64);
    EXPECT_EQ(img->grey.rows, 48);
    EXPECT_EQ(img->grey.at<std::uint8_t>(10, 10), 255);
    EXPECT_EQ(img->frame, static_cast<std::int64_t>(t.size()));
    t.push_back(img->t_capture_s);
  }
  const double t_end = live_clock_s();
  EXPECT_FALSE(src->next().has_value());  // stays ended
  ASSERT_EQ(t.size(), 12u);
  EXPECT_EQ(src->stats().frames, 12);
  EXPECT_EQ(src->stats().converted, 12);
  // Stamped on the steady clock, in real time: 11 periods of 10 ms apart.
  EXPECT_GE(t.front(), t_open);
  EXPECT_LE(t.back(), t_end);
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_GT(t[i], t[i - 1]);
  EXPECT_NEAR(t.back() - t.front(), 0.11, 0.04);
  ASSERT_FALSE(src->stats().problems.empty());
  EXPECT_NE(src->stats().problems.back().find("the stream ended after 12 frames"), std::string::npos);
  EXPECT_NE(src->describe().find("GStreamer pipeline 'videotestsrc"), std::string::npos) << src->describe();
}

// A consumer slower than the camera: the source keeps the newest frames
// (a queue of LiveCameraSource's kQueue = 8) and counts the others as
// dropped, not as unreadable. appsink keeps every buffer here, so that
// all 30 reach the source's own queue.
TEST(LiveCameraSource, FramesASlowConsumerMissesAreCountedAsDropped) {
  VIGIL_REQUIRE_GSTREAMER_BASE();
  std::string error;
  auto src = open_image_source(
      "gst:videotestsrc is-live=true num-buffers=30 pattern=white ! "
      "video/x-raw,format=GRAY8,width=64,height=48,framerate=100/1 ! appsink max-buffers=64",
      &error);
  ASSERT_TRUE(src) << error;
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // all 30 arrive meanwhile (0.3 s)
  std::int64_t delivered = 0;
  std::int64_t last = -1;
  while (auto img = src->next()) {
    EXPECT_GT(img->frame, last);  // oldest dropped first: what is left is in order
    last = img->frame;
    ++delivered;
  }
  EXPECT_EQ(delivered, 8);
  EXPECT_EQ(last, 29) << "the newest frame is kept";
  EXPECT_EQ(src->stats().frames, 8);
  EXPECT_EQ(src->stats().dropped, 22);
  EXPECT_EQ(src->stats().unreadable, 0);
}

}  // namespace
}  // namespace vigil
