#pragma once
// Live cameras through OpenCV's videoio, for `vigil stereo --cam NAME=...`:
//   cam:N          camera device N through any backend (V4L2: /dev/videoN);
//   gst:PIPELINE   a GStreamer pipeline ending in appsink (cv::CAP_GSTREAMER):
//                  USB cameras through v4l2src, GigE Vision and USB3 Vision
//                  cameras through aravissrc, network streams, or any
//                  source that plays in real time.
// Each source grabs in a thread of its own and stamps each frame on the
// steady clock when grab() returns (see live_camera_source.cc for why not
// the pipeline's own timestamps): the one clock all cameras of this process
// share, so the FrameMatcher can pair them by time. Up to 8 frames wait for
// next(); beyond that the oldest is dropped (counted as unreadable).

#include <memory>
#include <string>

#include "vigil/stereo/sources/image_sequence.h"

namespace vigil {

// Whether spec names a live source (starts with "cam:" or "gst:").
bool is_live_source(const std::string& spec);

// Opens a live source; on failure a null source and a message in `error`
// that says what was tried and what to check.
std::unique_ptr<ImageSource> open_live_source(const std::string& spec, std::string* error);

// Whether this OpenCV build has the GStreamer backend (without it no gst:
// source can open).
bool opencv_has_gstreamer();

// The time base of live frames: std::chrono::steady_clock in seconds
// (CLOCK_MONOTONIC on Linux, the same in every process of the machine).
double live_clock_s();

}  // namespace vigil
