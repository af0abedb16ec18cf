#include "vigil/stereo/sources/image_sequence.h"

#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vigil {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path p = vigil::testing::temp_dir("image_sequence") / name;
  fs::remove_all(p);
  return p;
}

cv::Mat random_grey(std::mt19937& rng, int w = 64, int h = 48) {
  cv::Mat m(h, w, CV_8UC1);
  std::uniform_int_distribution<int> u(0, 255);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(u(rng));
  return m;
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::vector<CapturedImage> read_all(ImageSource& src) {
  std::vector<CapturedImage> out;
  while (auto img = src.next()) out.push_back(std::move(*img));
  return out;
}

bool mentions(const ImageSourceStats& s, const std::string& part) {
  for (const auto& p : s.problems)
    if (p.find(part) != std::string::npos) return true;
  return false;
}

std::string all_problems(const ImageSourceStats& s) {
  std::string out;
  for (const auto& p : s.problems) out += p + "\n";
  return out;
}

void round_trip(const std::string& ext) {
  const fs::path dir = fresh_dir("round_trip" + ext) / "nested";
  std::mt19937 rng(17);
  std::vector<cv::Mat> frames;
  // Times that are not short decimals, to show they come back exactly.
  const std::vector<double> times{0.1, 0.1 + 1.0 / 3.0, 1.0 / 3.0 + 0.5, 12345.000001, 12345.000002};
  {
    ImageSequenceWriter w(dir, ext);
    for (std::size_t i = 0; i < times.size(); ++i) {
      frames.push_back(random_grey(rng));
      ASSERT_EQ(w.write(frames.back(), times[i]), "");
      // Flushed as it goes: the line is on disk while the writer is open.
      EXPECT_EQ(lines_of(dir / "times.csv").size(), i + 2);
    }
    EXPECT_EQ(w.written(), 5);
  }
  EXPECT_TRUE(fs::exists(dir / ("000004" + ext)));
  EXPECT_EQ(lines_of(dir / "times.csv").front(), "frame,t_s");
  std::string error;
  auto src = open_image_source(dir.string(), &error);
  ASSERT_TRUE(src) << error;
  EXPECT_EQ(error, "");
  const auto got = read_all(*src);
  ASSERT_EQ(got.size(), times.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].frame, static_cast<std::int64_t>(i));
    EXPECT_EQ(got[i].t_capture_s, times[i]);
    EXPECT_TRUE(same_pixels(got[i].grey, frames[i])) << "frame " << i;
    const ImageView v = got[i].view();
    EXPECT_EQ(v.width, 64);
    EXPECT_EQ(v.height, 48);
    EXPECT_EQ(v.at(10, 20), frames[i].at<std::uint8_t>(20, 10));
  }
  EXPECT_EQ(src->stats().frames, 5);
  EXPECT_EQ(src->stats().unreadable + src->stats().bad_times + src->stats().converted, 0);
  EXPECT_FALSE(src->next().has_value());
  EXPECT_NE(src->describe().find(dir.string()), std::string::npos);
}

TEST(ImageSequence, WriterThenReaderIsExactForPng) { round_trip(".png"); }
TEST(ImageSequence, WriterThenReaderIsExactForPgm) { round_trip(".pgm"); }

TEST(ImageSequence, CorruptMissingAndMisfitFramesAreCountedNotFatal) {
  const fs::path dir = fresh_dir("corrupt");
  std::mt19937 rng(4);
  std::vector<cv::Mat> frames;
  {
    ImageSequenceWriter w(dir);
    for (int i = 0; i < 7; ++i) {
      frames.push_back(random_grey(rng));
      ASSERT_EQ(w.write(frames.back(), 0.01 * i), "");
    }
  }
  fs::resize_file(dir / "000002.png", fs::file_size(dir / "000002.png") / 2);  // truncated
  std::ofstream(dir / "000003.png") << "not a png at all";                        // garbage
  fs::remove(dir / "000004.png");                                                  // missing
  cv::imwrite((dir / "000005.png").string(), random_grey(rng, 32, 48));            // another size
  std::string error;
  auto src = open_image_source(dir.string(), &error);
  ASSERT_TRUE(src) << error;
  const auto got = read_all(*src);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].frame, 0);
  EXPECT_EQ(got[1].frame, 1);
  EXPECT_EQ(got[2].frame, 6);
  EXPECT_TRUE(same_pixels(got[2].grey, frames[6]));
  EXPECT_EQ(got[2].t_capture_s, 0.01 * 6);
  const ImageSourceStats& s = src->stats();
  EXPECT_EQ(s.frames, 3);
  EXPECT_EQ(s.unreadable, 4);
  EXPECT_EQ(s.bad_times, 0);
  EXPECT_TRUE(mentions(s, (dir / "000002.png").string() + ": cannot decode")) << all_problems(s);
  EXPECT_TRUE(mentions(s, (dir / "000003.png").string() + ": cannot decode")) << all_problems(s);
  EXPECT_TRUE(mentions(s, (dir / "000004.png").string() + " (or .pgm): missing, listed in times.csv line 6"))
      << all_problems(s);
  EXPECT_TRUE(mentions(s, "000005.png is 32x48 px, earlier frames 64x48")) << all_problems(s);
}

TEST(ImageSequence, BadTimesLinesAreCountedAndSkipped) {
  const fs::path dir = fresh_dir("bad_times");
  fs::create_directories(dir);
  std::mt19937 rng(8);
  for (int i = 0; i < 12; ++i) cv::imwrite((dir / cv::format("%06d.pgm", i)).string(), random_grey(rng));
  // Windows line ends, a blank line and spaces are tolerated; the rest is not.
  std::ofstream(dir / "times.csv") << "frame,t_s\r\n"
                                      "0,0.10\r\n"      // line 2: good
                                      "garbage\r\n"     // line 3
                                      "1\r\n"           // line 4: no time
                                      "2,nan\r\n"       // line 5
                                      "3,0.05\r\n"      // line 6: backwards
                                      "\r\n"
                                      " 4 , 0.20 \r\n"  // line 8: good
                                      "5,0.20\r\n"      // line 9: same time
                                      "4,0.30\r\n"      // line 10: frame again
                                      "-6,0.35\r\n"     // line 11: negative frame
                                      "7,0.4x\r\n"      // line 12: trailing junk
                                      "9,0.50\r\n"      // line 13: good, frames may be left out
                                      "11,1e-0\r\n";    // line 14: good
  std::string error;
  auto src = open_image_source(dir.string(), &error);
  ASSERT_TRUE(src) << error;
  const ImageSourceStats& s = src->stats();
  EXPECT_EQ(s.bad_times, 8) << all_problems(s);
  const auto got = read_all(*src);
  ASSERT_EQ(got.size(), 4u);
  const std::vector<std::int64_t> frames{0, 4, 9, 11};
  const std::vector<double> times{0.10, 0.20, 0.50, 1.0};
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].frame, frames[i]);
    EXPECT_EQ(got[i].t_capture_s, times[i]);
  }
  EXPECT_EQ(s.unreadable, 0);
  const std::string csv = (dir / "times.csv").string();
  EXPECT_TRUE(mentions(s, csv + " line 3: 'garbage' is not 'frame,t_s'")) << all_problems(s);
  EXPECT_TRUE(mentions(s, csv + " line 4: '1' is not 'frame,t_s'")) << all_problems(s);
  EXPECT_TRUE(mentions(s, csv + " line 5: frame 2 has time nan, not a finite number")) << all_problems(s);
  EXPECT_TRUE(mentions(s, csv + " line 6: frame 3 at 0.05 s is earlier than frame 0 at 0.1 s (line 2)"))
      << all_problems(s);
  EXPECT_TRUE(mentions(s, csv + " line 9: frame 5 at 0.2 s has the same time as frame 4")) << all_problems(s);
  EXPECT_TRUE(mentions(s, csv + " line 10: frame 4 comes after frame 4 (line 8)")) << all_problems(s);
  EXPECT_TRUE(mentions(s, csv + " line 12: '7,0.4x' is not 'frame,t_s'")) << all_problems(s);
}

TEST(ImageSequence, ColourAndSixteenBitFramesAreConvertedToGrey) {
  const fs::path dir = fresh_dir("colour");
  fs::create_directories(dir);
  std::mt19937 rng(21);
  cv::Mat bgr(48, 64, CV_8UC3);
  cv::Mat planes[3] = {random_grey(rng), random_grey(rng), random_grey(rng)};
  cv::merge(planes, 3, bgr);
  cv::Mat deep(48, 64, CV_16UC1);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) deep.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(21 * (x + 64 * y));
  const cv::Mat grey = random_grey(rng);
  cv::imwrite((dir / "000000.png").string(), bgr);
  cv::imwrite((dir / "000001.png").string(), deep);
  cv::imwrite((dir / "000002.png").string(), grey);
  std::ofstream(dir / "times.csv") << "frame,t_s\n0,1\n1,2\n2,3\n";
  std::string error;
  auto src = open_image_source(dir.string(), &error);
  ASSERT_TRUE(src) << error;
  const auto got = read_all(*src);
  ASSERT_EQ(got.size(), 3u);
  for (const auto& g : got) EXPECT_EQ(g.grey.type(), CV_8UC1);
  cv::Mat want;
  cv::cvtColor(bgr, want, cv::COLOR_BGR2GRAY);
  EXPECT_TRUE(same_pixels(got[0].grey, want));
  // The 16-bit value divided by 256, rounded: the top eight bits.
  double worst = 0.0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      worst = std::max(worst, std::abs(got[1].grey.at<std::uint8_t>(y, x) - deep.at<std::uint16_t>(y, x) / 256.0));
  EXPECT_LE(worst, 0.5);
  EXPECT_EQ(got[1].grey.at<std::uint8_t>(47, 63), 252);  // 64491 / 256 = 251.9
  EXPECT_TRUE(same_pixels(got[2].grey, grey));
  EXPECT_EQ(src->stats().converted, 2);
  EXPECT_EQ(src->stats().frames, 3);
}

TEST(ImageSequence, FolderErrorsNameThePath) {
  std::string error;
  const fs::path none = fresh_dir("does_not_exist");
  EXPECT_FALSE(open_image_source(none.string(), &error));
  EXPECT_EQ(error, none.string() + ": no such file or folder");

  const fs::path no_times = fresh_dir("no_times");
  fs::create_directories(no_times);
  EXPECT_FALSE(open_image_source(no_times.string(), &error));
  EXPECT_NE(error.find((no_times / "times.csv").string() + ": missing"), std::string::npos) << error;

  const fs::path bad_header = fresh_dir("bad_header");
  fs::create_directories(bad_header);
  std::ofstream(bad_header / "times.csv") << "\nt_s,frame\n0,0.1\n";
  EXPECT_FALSE(open_image_source(bad_header.string(), &error));
  EXPECT_EQ(error, (bad_header / "times.csv").string() + " line 2: header is 't_s,frame', expected 'frame,t_s'");

  const fs::path empty = fresh_dir("empty_times");
  fs::create_directories(empty);
  std::ofstream(empty / "times.csv") << "";
  EXPECT_FALSE(open_image_source(empty.string(), &error));
  EXPECT_NE(error.find("empty, expected the header 'frame,t_s'"), std::string::npos) << error;

  // A header alone is an empty sequence, not an error.
  std::ofstream(empty / "times.csv") << "frame,t_s\n";
  auto src = open_image_source(empty.string(), &error);
  ASSERT_TRUE(src) << error;
  EXPECT_FALSE(src->next().has_value());
}

TEST(ImageSequence, LiveCameraErrors) {
  std::string error;
  EXPECT_FALSE(open_image_source("cam:left", &error));
  EXPECT_EQ(error, "'cam:left': expected cam:N with N a camera number (0 for /dev/video0)");
  EXPECT_FALSE(open_image_source("cam:-1", &error));
  EXPECT_NE(error.find("expected cam:N"), std::string::npos);
  // No test machine has 90 cameras.
  EXPECT_FALSE(open_image_source("cam:90", &error));
  EXPECT_NE(error.find("cam:90: cannot open camera 90"), std::string::npos) << error;
}

TEST(ImageSequenceWriter, RefusesWhatTheReaderWouldSkip) {
  const fs::path dir = fresh_dir("writer_refuses");
  ImageSequenceWriter w(dir);
  std::mt19937 rng(2);
  EXPECT_EQ(w.write(random_grey(rng), 1.0), "");
  const std::string next = (dir / "000001.png").string();
  EXPECT_EQ(w.write(random_grey(rng), 1.0), next + ": not written, time 1 s is not after the previous frame's 1 s");
  EXPECT_NE(w.write(random_grey(rng), std::nan("")).find("time nan s is not after"), std::string::npos);
  cv::Mat colour(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  EXPECT_NE(w.write(colour, 2.0).find(next + ": not written, the frame is not 8-bit grey"), std::string::npos);
  EXPECT_EQ(w.written(), 1);
  EXPECT_EQ(w.write(random_grey(rng), 2.0), "");
  EXPECT_EQ(lines_of(dir / "times.csv"), (std::vector<std::string>{"frame,t_s", "0,1", "1,2"}));

  ImageSequenceWriter jpeg(fresh_dir("writer_jpeg"), ".jpg");
  EXPECT_NE(jpeg.write(random_grey(rng), 1.0).find("extension '.jpg' is not .png or .pgm"), std::string::npos);

  // A folder where a file is: the error names it, every write returns it.
  const fs::path blocker = fresh_dir("writer_blocked");
  std::ofstream(blocker.string()) << "a file";
  ImageSequenceWriter blocked(blocker / "sub");
  const std::string e = blocked.write(random_grey(rng), 1.0);
  EXPECT_NE(e.find("cannot create the folder"), std::string::npos) << e;
  EXPECT_EQ(blocked.write(random_grey(rng), 2.0), e);
  fs::remove(blocker);
}

// Writes an MJPG .avi of uniform frames whose grey levels encode the frame
// index; false when this OpenCV build cannot write one.
bool write_mjpg(const fs::path& file, int n, double fps) {
  cv::VideoWriter w;
  if (!w.open(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, cv::Size(64, 48), false)) return false;
  for (int i = 0; i < n; ++i) w.write(cv::Mat(48, 64, CV_8UC1, cv::Scalar(20 + 20 * i)));
  w.release();
  return fs::exists(file) && fs::file_size(file) > 0;
}

TEST(ImageSequenceVideo, ReadsFramesWithContainerTimesOrTimesCsv) {
  const fs::path dir = fresh_dir("video");
  fs::create_directories(dir);
  const fs::path video = dir / "left.avi";
  if (!write_mjpg(video, 10, 25.0)) {
    GTEST_SKIP() << "this OpenCV's videoio cannot write an MJPG .avi here (no encoder or backend), so video "
                    "reading is not tested";
  }
  std::string error;
  {
    auto src = open_image_source(video.string(), &error);
    ASSERT_TRUE(src) << error;
    EXPECT_NE(src->describe().find("times from the container"), std::string::npos) << src->describe();
    const auto got = read_all(*src);
    ASSERT_EQ(got.size(), 10u) << all_problems(src->stats());
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].frame, static_cast<std::int64_t>(i));
      EXPECT_NEAR(got[i].t_capture_s, i / 25.0, 1e-6);
      EXPECT_EQ(got[i].grey.type(), CV_8UC1);
      EXPECT_NEAR(cv::mean(got[i].grey)[0], 20 + 20 * i, 3.0) << "frame " << i;  // MJPG is lossy
    }
    // OpenCV's decoders hand out BGR frames, even of a grey video: each is
    // converted and counted.
    EXPECT_EQ(src->stats().converted, 10);
  }
  // left.times.csv beside it: its times win; unlisted frames are skipped.
  std::ofstream(dir / "left.times.csv") << "frame,t_s\n0,100.5\n1,100.6\nrubbish\n3,100.8\n4,100.7\n9,101.5\n";
  auto src = open_image_source(video.string(), &error);
  ASSERT_TRUE(src) << error;
  const auto got = read_all(*src);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got[0].t_capture_s, 100.5);
  EXPECT_EQ(got[1].t_capture_s, 100.6);
  EXPECT_EQ(got[2].frame, 3);
  EXPECT_EQ(got[2].t_capture_s, 100.8);
  EXPECT_NEAR(cv::mean(got[2].grey)[0], 80, 3.0);
  EXPECT_EQ(got[3].frame, 9);
  EXPECT_EQ(got[3].t_capture_s, 101.5);
  // Two bad lines, then frames 2, 4, 5, 6, 7 and 8 with no time.
  EXPECT_EQ(src->stats().bad_times, 2 + 6) << all_problems(src->stats());
  EXPECT_TRUE(mentions(src->stats(), "frame 2 has no usable time in " + (dir / "left.times.csv").string()));

  // A video without its own times file takes the folder's times.csv; one
  // that lists more frames than the video holds is pointed out.
  const fs::path right = dir / "right.avi";
  ASSERT_TRUE(write_mjpg(right, 3, 25.0));
  std::ofstream(dir / "times.csv") << "frame,t_s\n0,7\n1,8\n2,9\n3,10\n4,11\n5,12\n";
  auto other = open_image_source(right.string(), &error);
  ASSERT_TRUE(other) << error;
  const auto got_right = read_all(*other);
  ASSERT_EQ(got_right.size(), 3u);
  EXPECT_EQ(got_right[2].t_capture_s, 9.0);
  EXPECT_TRUE(mentions(other->stats(), (dir / "times.csv").string() + " lists frames up to 5 but " + right.string() +
                                           " has only 3"))
      << all_problems(other->stats());
}

TEST(ImageSequenceVideo, NotAVideoIsAnError) {
  const fs::path dir = fresh_dir("not_video");
  fs::create_directories(dir);
  std::ofstream(dir / "notes.avi") << "plain text";
  std::string error;
  EXPECT_FALSE(open_image_source((dir / "notes.avi").string(), &error));
  EXPECT_EQ(error, (dir / "notes.avi").string() +
                       ": OpenCV cannot open it as a video (not a video, or no backend or codec for it)");
}

// --- frame matching -------------------------------------------------------------

// Frames at given times; each frame's single pixel holds its index.
class ListSource final : public ImageSource {
 public:
  explicit ListSource(std::vector<double> times) : times_(std::move(times)) {}
  std::optional<CapturedImage> next() override {
    ++calls;
    if (pos_ == times_.size()) return std::nullopt;
    CapturedImage img;
    img.grey = cv::Mat(1, 1, CV_8UC1, cv::Scalar(static_cast<double>(pos_)));
    img.frame = static_cast<std::int64_t>(pos_);
    img.t_capture_s = times_[pos_++];
    ++stats_.frames;
    return img;
  }
  const ImageSourceStats& stats() const override { return stats_; }
  std::string describe() const override { return "list"; }
  int calls = 0;

 private:
  std::vector<double> times_;
  std::size_t pos_ = 0;
  ImageSourceStats stats_;
};

struct Matched {
  std::vector<double> t;
  std::vector<std::vector<std::int64_t>> frames;
};
Matched run_matcher(FrameMatcher& m) {
  Matched out;
  while (auto set = m.next()) {
    out.t.push_back(set->t_capture_s);
    std::vector<std::int64_t> f;
    for (const auto& img : set->images) f.push_back(img.frame);
    out.frames.push_back(f);
  }
  return out;
}

std::vector<std::unique_ptr<ImageSource>> lists(std::vector<std::vector<double>> times) {
  std::vector<std::unique_ptr<ImageSource>> out;
  for (auto& t : times) out.push_back(std::make_unique<ListSource>(std::move(t)));
  return out;
}

TEST(FrameMatcher, PairsFramesWithinToleranceAndCountsTheRest) {
  // 100 Hz cameras with a little jitter; camera 1 drops its third frame and
  // camera 0 its sixth; camera 1 has one extra frame at the start.
  FrameMatcher m(lists({{0.000, 0.010, 0.020, 0.030, 0.040, 0.060, 0.070},
                        {-0.010, 0.001, 0.0105, 0.0295, 0.041, 0.0498, 0.0602, 0.0699}}),
                 0.002);
  const Matched got = run_matcher(m);
  const std::vector<std::vector<std::int64_t>> want{{0, 1}, {1, 2}, {3, 3}, {4, 4}, {5, 6}, {6, 7}};
  EXPECT_EQ(got.frames, want);
  EXPECT_EQ(got.t, (std::vector<double>{0.000, 0.010, 0.0295, 0.040, 0.060, 0.0699}));
  // Camera 1's -0.010 and 0.0498, camera 0's 0.020.
  EXPECT_EQ(m.unmatched(), 3);
}

TEST(FrameMatcher, ThreeCamerasAndAnOffsetBeyondTolerance) {
  FrameMatcher three(lists({{1.0, 2.0, 3.0}, {1.0005, 2.0005, 3.0}, {0.9996, 2.1, 2.9999}}), 0.001);
  const Matched got = run_matcher(three);
  EXPECT_EQ(got.frames, (std::vector<std::vector<std::int64_t>>{{0, 0, 0}, {2, 2, 2}}));
  EXPECT_EQ(got.t, (std::vector<double>{0.9996, 2.9999}));
  EXPECT_EQ(three.unmatched(), 3);  // 2.0, 2.0005 and 2.1

  // Clocks 5 ms apart with a 1 ms tolerance: nothing matches.
  FrameMatcher apart(lists({{0.0, 0.01, 0.02}, {0.005, 0.015, 0.025}}), 0.001);
  EXPECT_TRUE(run_matcher(apart).frames.empty());
  EXPECT_EQ(apart.unmatched(), 6);
}

TEST(FrameMatcher, StopsReadingWhenOneCameraEnds) {
  auto sources = lists({{0.0, 0.1, 0.2, 0.3, 0.4}, {0.0, 0.1}});
  const auto* longer = static_cast<const ListSource*>(sources[0].get());
  FrameMatcher m(std::move(sources), 0.01);
  EXPECT_EQ(run_matcher(m).frames.size(), 2u);
  // The longer camera's third frame was read and had no partner; the rest
  // was never read, even when asked again.
  EXPECT_EQ(m.unmatched(), 1);
  const int calls = longer->calls;
  EXPECT_FALSE(m.next().has_value());
  EXPECT_FALSE(m.next().has_value());
  EXPECT_EQ(longer->calls, calls);
}

TEST(FrameMatcher, RejectsBadArguments) {
  EXPECT_THROW(FrameMatcher(lists({{0.0}}), -0.1), std::invalid_argument);
  EXPECT_THROW(FrameMatcher(lists({{0.0}}), std::nan("")), std::invalid_argument);
  std::vector<std::unique_ptr<ImageSource>> with_null;
  with_null.push_back(nullptr);
  EXPECT_THROW(FrameMatcher(std::move(with_null), 0.001), std::invalid_argument);
  FrameMatcher none({}, 0.001);
  EXPECT_FALSE(none.next().has_value());
}

TEST(FrameMatcher, MatchesTwoImageSequencesFromDisk) {
  const fs::path left = fresh_dir("match_left"), right = fresh_dir("match_right");
  std::mt19937 rng(30);
  {
    ImageSequenceWriter l(left), r(right);
    for (int i = 0; i < 6; ++i) {
      ASSERT_EQ(l.write(random_grey(rng), 10.0 + 0.004 * i), "");
      if (i != 2) {  // right drops one
        ASSERT_EQ(r.write(random_grey(rng), 10.0 + 0.004 * i + 2e-4), "");
      }
    }
  }
  std::string error;
  std::vector<std::unique_ptr<ImageSource>> sources;
  sources.push_back(open_image_source(left.string(), &error));
  sources.push_back(open_image_source(right.string(), &error));
  ASSERT_TRUE(sources[0] && sources[1]) << error;
  FrameMatcher m(std::move(sources), 1e-3);
  const Matched got = run_matcher(m);
  // Right's files are numbered 0..4: its frame 2 is left's frame 3.
  EXPECT_EQ(got.frames, (std::vector<std::vector<std::int64_t>>{{0, 0}, {1, 1}, {3, 2}, {4, 3}, {5, 4}}));
  EXPECT_EQ(m.unmatched(), 1);
  EXPECT_EQ(m.sources()[1]->stats().frames, 5);
}

}  // namespace
}  // namespace vigil
