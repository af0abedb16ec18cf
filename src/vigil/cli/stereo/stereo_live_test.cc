// The juggling sensor on live GStreamer streams, end to end through the CLI.
// `vigil sim juggle two` renders 3 s at 60 Hz; this test then plays both
// cameras' frames in real time into two FIFOs, frame k of both at
// T0 + k/60 (as a hardware trigger would), and `vigil stereo` reads each as
// --cam NAME=gst:filesrc location=FIFO ! rawvideoparse ... ! appsink: two
// independent live pipelines whose frames are stamped on the steady clock at
// grab and paired by the FrameMatcher. The test knows when it sent each
// frame, so it measures the stamping delay, checks that every field paired
// the two cameras' same frame, and scores the tracks against the truth once
// shifted by T0 and that delay.
//
// Why not a GStreamer source that plays the files itself (multifilesrc !
// pngdec ! ... sync=true)? Each `gst:` source is its own pipeline with its
// own base time, set when OpenCV starts it; the two cameras would run
// shifted by the time between the two opens, as two free-running cameras
// would, and no frame pairs would fall within the tolerance. A rig's
// cameras are triggered together; the writer here is that trigger.
//
// Skips, with the reason, where OpenCV has no GStreamer backend or
// rawvideoparse/appsink (gstreamer1.0-plugins-base) are missing.
#include "vigil/stereo/sources/live_camera_source.h"
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

namespace vigil {
namespace {

using std::chrono::milliseconds;
namespace fs = std::filesystem;

// 60 Hz, the renders' rate. (At 30 Hz the juggle is harder to track: the
// estimate's median rose to 7 mm and a third of the in-view instants were
// lost.) The test needs the machine's cores: with two builds running
// beside it, 15-30 % of the pairs were lost and it failed; scripts/test
// runs it alone.
constexpr double kFps = 60.0;
constexpr double kPairToleranceS = 0.004;
constexpr int kWidth = 640, kHeight = 512;
constexpr double kDurationS = 3.0;
constexpr double kPrerollLeadS = 0.3;

std::chrono::steady_clock::time_point at(double t_s) {
  return std::chrono::steady_clock::time_point(
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t_s)));
}

// Writes all of data to a non-blocking fd, waiting while the pipe is full;
// false when nothing could be written for 5 s (the reader is gone or stuck)
// or stop was set.
bool write_all(int fd, const std::uint8_t* data, std::size_t n, const std::atomic<bool>& stop) {
  std::size_t off = 0;
  auto last_progress = std::chrono::steady_clock::now();
  while (off < n && !stop) {
    const ssize_t r = ::write(fd, data + off, n - off);
    if (r > 0) {
      off += static_cast<std::size_t>(r);
      last_progress = std::chrono::steady_clock::now();
      continue;
    }
    if (r < 0 && errno != EAGAIN && errno != EINTR) return false;
    if (std::chrono::steady_clock::now() - last_progress > std::chrono::seconds(5)) return false;
    pollfd p{fd, POLLOUT, 0};
    ::poll(&p, 1, 50);
  }
  return off == n;
}

// Whether a process other than this one has path open (vigil's filesrc has
// opened its FIFO). The names are unique to this test run.
bool opened_by_another_process(const fs::path& path) {
  const std::string self = std::to_string(::getpid());
  // Processes come and go while they are listed: every step takes an
  // error code rather than throwing.
  std::error_code ec;
  for (fs::directory_iterator proc("/proc", ec), end; !ec && proc != end; proc.increment(ec)) {
    const std::string name = proc->path().filename().string();
    if (name.empty() || !std::isdigit(static_cast<unsigned char>(name[0])) || name == self) continue;
    std::error_code ec2;
    for (fs::directory_iterator fd(proc->path() / "fd", ec2); !ec2 && fd != end; fd.increment(ec2)) {
      std::error_code ec3;
      if (fs::read_symlink(fd->path(), ec3) == path) return true;
    }
  }
  return false;
}

// Copies a CSV's header, then each data row as row(line) makes it.
template <typename Row>
void rewrite_rows(const fs::path& in, const fs::path& out, Row row) {
  std::ifstream is(in);
  std::ofstream os(out);
  std::string line;
  std::getline(is, line);
  os << line << "\n";
  while (std::getline(is, line)) os << row(line) << "\n";
}

// A CSV with t_s first: every t_s shifted by -shift_s, written to out.
void shift_times(const fs::path& in, const fs::path& out, double shift_s) {
  rewrite_rows(in, out, [&](const std::string& line) {
    const auto comma = line.find(',');
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6f", std::stod(line.substr(0, comma)) - shift_s);
    return buf + line.substr(comma);
  });
}

// The 1 kHz tracks shifted by -shift_s, each row moved onto the truth's
// millisecond grid along its own velocity (0.5 ms at most; gravity's part of
// that is a micrometre): stereo-eval pairs outputs with truth instants.
void shift_tracks_to_grid(const fs::path& in, const fs::path& out, double shift_s) {
  rewrite_rows(in, out, [&](const std::string& line) {
    std::vector<std::string> f;
    std::istringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) f.push_back(cell);
    const double t = std::stod(f[0]) - shift_s;
    const double grid = std::round(t * 1e3) * 1e-3;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.6f,%s,%.6f,%.6f,%.6f", grid, f[1].c_str(),
                  std::stod(f[2]) + std::stod(f[5]) * (grid - t), std::stod(f[3]) + std::stod(f[6]) * (grid - t),
                  std::stod(f[4]) + std::stod(f[7]) * (grid - t));
    std::string row = buf;
    for (std::size_t i = 5; i < f.size(); ++i) row += "," + f[i];
    return row;
  });
}

std::vector<double> first_column(const fs::path& csv) {
  std::ifstream is(csv);
  std::string line;
  std::getline(is, line);
  std::vector<double> v;
  while (std::getline(is, line)) v.push_back(std::stod(line.substr(0, line.find(','))));
  return v;
}

std::string rawvideo_pipeline(const fs::path& fifo) {
  // blocksize: one frame per read. sync=false: a frame is delivered when it
  // arrives (the file's timestamps mean nothing here). drop=true
  // max-buffers=1: a consumer that falls behind skips frames rather than
  // stamping old ones late (live_camera_source.cc).
  return "gst:filesrc location=" + fifo.string() + " blocksize=" + std::to_string(kWidth * kHeight) +
         " ! rawvideoparse width=" + std::to_string(kWidth) + " height=" + std::to_string(kHeight) +
         " format=gray8 framerate=" + std::to_string(static_cast<int>(kFps)) + "/1 ! appsink sync=false drop=true max-buffers=1";
}

TEST(StereoLive, TwoGStreamerStreamsAreMatchedAndBothBallsTracked) {
  if (!opencv_has_gstreamer()) GTEST_SKIP() << "this OpenCV has no GStreamer backend: live gst: sources cannot run";
  const fs::path dir = testing::temp_dir("stereo_live");
  {
    // Also builds GStreamer's plugin registry cache, which the first
    // pipeline of a fresh machine takes seconds for, before the clock runs.
    const fs::path probe = dir / "probe.raw";
    std::ofstream(probe, std::ios::binary) << std::string(16 * 16, '\x40');
    cv::VideoCapture cap("filesrc location=" + probe.string() +
                             " ! rawvideoparse width=16 height=16 format=gray8 framerate=10/1 ! appsink",
                         cv::CAP_GSTREAMER);
    if (!cap.isOpened())
      GTEST_SKIP() << "GStreamer cannot run filesrc ! rawvideoparse ! appsink (gstreamer1.0-plugins-base missing?)";
  }

  const fs::path data = dir / "data";
  fs::remove_all(data);
  testing::Child sim({testing::vigil_binary(), "sim", "juggle", "two", "--out", data.string(), "--duration",
                      std::to_string(kDurationS), "--fps", std::to_string(static_cast<int>(kFps)), "--width", std::to_string(kWidth), "--height",
                      std::to_string(kHeight), "--ext", ".pgm", "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(120000)), 0) << sim.output();

  // The frames, in memory, so that reading them cannot disturb the pace.
  std::vector<std::vector<cv::Mat>> frames(2);
  const char* cams[2] = {"left", "right"};
  for (int c = 0; c < 2; ++c) {
    for (int k = 0;; ++k) {
      char name[16];
      std::snprintf(name, sizeof name, "%06d.pgm", k);
      cv::Mat m = cv::imread((data / cams[c] / name).string(), cv::IMREAD_GRAYSCALE);
      if (m.empty()) break;
      ASSERT_TRUE(m.isContinuous() && m.cols == kWidth && m.rows == kHeight);
      frames[c].push_back(m);
    }
  }
  const int n = static_cast<int>(frames[0].size());
  ASSERT_EQ(n, static_cast<int>(std::lround(kDurationS * kFps)));
  ASSERT_EQ(frames[1].size(), frames[0].size());

  // The FIFOs. Held open read-write so that neither side's open blocks; the
  // test's descriptor is the only writer, so closing it is the streams'
  // end of file. Close-on-exec: the child must not hold a writer.
  fs::path fifo[2];
  int fd[2];
  for (int c = 0; c < 2; ++c) {
    fifo[c] = dir / (std::string(cams[c]) + ".fifo");
    fs::remove(fifo[c]);
    ASSERT_EQ(::mkfifo(fifo[c].c_str(), 0600), 0) << fifo[c];
    fd[c] = ::open(fifo[c].c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    ASSERT_GE(fd[c], 0) << fifo[c];
    // Room for three frames, as a camera's driver has buffers: a reader
    // that is a little late does not hold the trigger back.
    ::fcntl(fd[c], F_SETPIPE_SZ, 1 << 20);
  }

  // Impacts on the live clock: T0 is fixed before vigil starts, so that the
  // impacts file (the paddle's reports, on the same clock) can be shifted.
  const double t0 = live_clock_s() + 2.0;
  shift_times(data / "impacts.csv", dir / "impacts_live.csv", -t0);

  testing::Child stereo({testing::vigil_binary(), "stereo", "--rig", (data / "rig.yaml").string(), "--cam",
                         "left=" + rawvideo_pipeline(fifo[0]), "--cam", "right=" + rawvideo_pipeline(fifo[1]),
                         "--impacts", (dir / "impacts_live.csv").string(), "--exposure", "0.004", "--tolerance",
                         std::to_string(kPairToleranceS), "--out", (dir / "tracks.csv").string(), "--points", (dir / "points.csv").string()});
  // vigil opens the cameras in order, and OpenCV's open of the left one
  // waits for its first frame: once the left FIFO is open, vigil is ready.
  bool ready = false;
  while (live_clock_s() < t0 - kPrerollLeadS - 0.05 && !(ready = opened_by_another_process(fifo[0])))
    std::this_thread::sleep_for(milliseconds(5));
  ASSERT_TRUE(ready) << "vigil stereo did not open its first camera within 1.6 s: " << stereo.output();

  // The trigger: frame k of both cameras at T0 + k/60.
  std::vector<double> sent(n, std::nan(""));
  std::atomic<bool> stop{false};
  std::atomic<bool> write_failed{false};
  std::thread trigger([&] {
    // A dark frame first, well before the scenario: OpenCV's open of each
    // pipeline waits for its first frame (preroll), and that frame is
    // delivered when the next camera is open too, stamped late. Dark, it
    // holds no ball to mislead the tracker.
    const cv::Mat dark = cv::Mat::zeros(kHeight, kWidth, CV_8UC1);
    std::this_thread::sleep_until(at(t0 - kPrerollLeadS));
    for (int c = 0; c < 2; ++c) write_failed = write_failed || !write_all(fd[c], dark.data, dark.total(), stop);
    for (int k = 0; k < n && !stop; ++k) {
      std::this_thread::sleep_until(at(t0 + k / kFps));
      sent[k] = live_clock_s();  // the trigger: both frames start now
      for (int c = 0; c < 2; ++c) {
        if (!write_all(fd[c], frames[c][k].data, frames[c][k].total(), stop)) {
          write_failed = true;
          stop = true;
        }
      }
    }
    ::close(fd[0]);
    ::close(fd[1]);
  });
  const auto rc = stereo.wait_exit(milliseconds(60000));
  stop = true;
  trigger.join();
  ASSERT_FALSE(write_failed) << "vigil stopped reading: " << stereo.output();
  ASSERT_EQ(rc, 0) << stereo.output();
  const std::string out = stereo.output();

  // Every frame grabbed from both streams, and their pairing.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("stereo: ([0-9]+) fields"))) << out;
  const int fields = std::stoi(m[1].str());
  int unmatched = 0;
  if (std::regex_search(out, m, std::regex("([0-9]+) frames had no partner"))) unmatched = std::stoi(m[1].str());
  std::vector<int> grabbed;
  const std::regex source_line("GStreamer pipeline '[^']*' \\(GSTREAMER, stamped at grab\\): ([0-9]+) frames");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), source_line);
       it != std::sregex_iterator(); ++it)
    grabbed.push_back(std::stoi((*it)[1].str()));
  ASSERT_EQ(grabbed.size(), 2u) << out;
  EXPECT_NE(out.find("the stream ended after"), std::string::npos) << out;

  // Each field's time against the trigger: which frame it was, how late.
  // Fields are stamped with the earlier of the pair (FrameMatcher).
  const std::vector<double> field_t = first_column(dir / "tracks.fields.csv");
  ASSERT_EQ(static_cast<int>(field_t.size()), fields);
  std::vector<double> delay;
  std::set<int> seen;
  int last_k = -1;
  int dark_fields = 0;
  for (double t : field_t) {
    if (t < t0 - 0.25 / kFps) {  // the dark preroll frame
      ++dark_fields;
      continue;
    }
    // The frame: the last one sent before it was stamped (a stamp can be
    // up to a field late on a busy machine, never early).
    int k = -1;
    while (k + 1 < n && std::isfinite(sent[k + 1]) && sent[k + 1] <= t) ++k;
    ASSERT_GE(k, 0) << t - t0;
    EXPECT_GT(k, last_k) << "a frame was used twice or out of order";
    last_k = k;
    seen.insert(k);
    delay.push_back(t - sent[k]);
  }
  ASSERT_FALSE(delay.empty()) << out;
  std::vector<double> sorted = delay;
  std::sort(sorted.begin(), sorted.end());
  const double median_delay = sorted[sorted.size() / 2];
  const double p95_delay = sorted[sorted.size() * 95 / 100];
  std::cout << "live: " << n << " frames sent per camera, grabbed " << grabbed[0] << " and " << grabbed[1] << ", "
            << fields << " fields matched, " << unmatched << " frames unpaired; delay from trigger to stamp: median "
            << median_delay * 1e3 << " ms, 95 % " << p95_delay * 1e3 << " ms, max " << sorted.back() * 1e3
            << " ms\n";
  // On a busy machine a few frames may be skipped (drop=true) or lose their
  // partner; most must come through, paired.
  EXPECT_LE(dark_fields, 1);
  EXPECT_GE(fields - dark_fields, n * 85 / 100) << out;
  EXPECT_LE(unmatched, n / 5) << out;  // measured 2-18 of 180
  EXPECT_LT(median_delay, 0.004) << out;

  // Scored against the truth in the scenario's time: t - T0 - the median
  // delay (the stamp is that much after the trigger).
  const double shift = t0 + median_delay;
  shift_tracks_to_grid(dir / "tracks.csv", dir / "tracks_sim.csv", shift);
  shift_times(dir / "points.csv", dir / "points_sim.csv", shift);
  std::set<int> ids;
  {
    std::ifstream is(dir / "tracks_sim.csv");
    std::string line;
    std::getline(is, line);
    while (std::getline(is, line)) {
      std::istringstream ls(line);
      std::string t, id;
      std::getline(ls, t, ',');
      std::getline(ls, id, ',');
      ids.insert(std::stoi(id));
    }
  }
  testing::Child eval({testing::vigil_binary(), "stereo-eval", "--rig", (data / "rig.yaml").string(), "--truth",
                       (data / "truth_1khz.csv").string(), "--tracks", (dir / "tracks_sim.csv").string(),
                       "--points", (dir / "points_sim.csv").string(), "--json"});
  ASSERT_EQ(eval.wait_exit(milliseconds(60000)), 0) << eval.output();
  const nlohmann::json e = nlohmann::json::parse(eval.output(), nullptr, false);
  ASSERT_TRUE(e.is_object()) << eval.output();
  std::cout << "live: balls " << ids.size() << ", identity swaps " << e["identity_swaps"] << ", track breaks "
            << e["track_breaks"] << ", lost in view " << e["lost_share_in_view"] << ", estimate median "
            << e["estimate_in_view"]["median_m"] << " m (raw " << e["raw_in_view"]["median_m"] << " m), 1 kHz output median "
            << e["output_in_view"]["median_m"] << " m\n";
  // Both balls acquired and never confused. (Starved of CPU by other
  // processes, a live run may lose a ball for a few fields and pick it up
  // again under a new id: at most once. scripts/test runs this test on its
  // own, after the others.)
  EXPECT_GE(ids.size(), 2u) << e.dump();
  EXPECT_LE(ids.size(), 3u) << e.dump();
  EXPECT_EQ(e["identity_swaps"], 0) << e.dump();
  EXPECT_LE(e["track_breaks"].get<int>(), 1) << e.dump();
  // Played in real time on a shared machine, a few frames lose their
  // partner (measured 0.6 to 8.6 % of the in-view instants lost, against 0
  // for the same files read from disk; once 26 %, with two other builds
  // running on the machine's two cores). What this test guards is live
  // capture: the stamps, the pairing (above) and tracking at all; the
  // tracker's accuracy is tested on files.
  EXPECT_LT(e["lost_share_in_view"].get<double>(), 0.4) << e.dump();
  EXPECT_LT(e["estimate_in_view"]["median_m"].get<double>(), 0.004) << e.dump();
}

TEST(StereoLive, ABadPipelineIsExplainedNotACrash) {
  const fs::path dir = testing::temp_dir("stereo_live_bad");
  std::ofstream(dir / "rig.yaml") << "%YAML:1.0\ncameras: []\n";
  // The rig check comes first; use a real rig.
  testing::Child sim({testing::vigil_binary(), "sim", "juggle", "one", "--out", (dir / "data").string(),
                      "--duration", "0.1", "--width", "64", "--height", "64", "--ext", ".pgm", "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(60000)), 0) << sim.output();
  testing::Child c({testing::vigil_binary(), "stereo", "--rig", (dir / "data" / "rig.yaml").string(), "--cam",
                    "left=gst:vigilnosuchsrc ! appsink", "--cam", "right=" + (dir / "data" / "right").string(),
                    "--out", (dir / "t.csv").string()});
  EXPECT_EQ(c.wait_exit(milliseconds(20000)), 1) << c.output();
  const std::string expect = opencv_has_gstreamer() ? "cannot open the GStreamer pipeline" : "no GStreamer backend";
  EXPECT_NE(c.output().find("vigil stereo: camera left: gst:vigilnosuchsrc ! appsink: "), std::string::npos)
      << c.output();
  EXPECT_NE(c.output().find(expect), std::string::npos) << c.output();
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// A live run has no end of its own: Ctrl-C ends it like the end of a
// recording, with its files completed and moved into place.
TEST(StereoLive, CtrlCEndsALiveRunWithItsFilesInPlace) {
  if (!opencv_has_gstreamer()) GTEST_SKIP() << "this OpenCV has no GStreamer backend: live gst: sources cannot run";
  const fs::path dir = testing::temp_dir("stereo_live_sigint");
  testing::Child sim({testing::vigil_binary(), "sim", "juggle", "one", "--out", (dir / "data").string(), "--duration",
                      "0.1", "--width", "64", "--height", "64", "--ext", ".pgm", "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(60000)), 0) << sim.output();
  const std::string camera =
      "gst:videotestsrc is-live=true pattern=black ! video/x-raw,format=GRAY8,width=64,height=64,framerate=30/1 ! "
      "appsink sync=false drop=true max-buffers=1";
  testing::Child stereo({testing::vigil_binary(), "stereo", "--rig", (dir / "data" / "rig.yaml").string(), "--cam",
                         "left=" + camera, "--cam", "right=" + camera, "--out", (dir / "tracks.csv").string()});
  std::this_thread::sleep_for(milliseconds(2500));
  stereo.signal(SIGINT);
  const auto rc = stereo.wait_exit(milliseconds(10000));
  ASSERT_TRUE(rc.has_value()) << "still running after SIGINT: " << stereo.output();
  EXPECT_EQ(*rc, 0) << stereo.output();
  ASSERT_TRUE(fs::exists(dir / "tracks.csv")) << stereo.output();
  std::ifstream in(dir / "tracks.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,sigma_m");
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".part-"), std::string::npos) << "a temporary left: " << e.path();
}

}  // namespace
}  // namespace vigil
