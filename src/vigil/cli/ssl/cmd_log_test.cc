// End to end: the built `vigil log` binary on logs the test writes.
#include "vigil/ssl/sources/log/log_samples.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <sstream>

#include <sys/wait.h>

namespace vigil::cli {
namespace {

namespace samples = log::samples;
using nlohmann::json;

struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

RunResult run_vigil(const std::string& args) {
  const std::string err_path = testing::temp_file("cmd_log", "stderr.txt");
  const std::string command = "'" + vigil::testing::vigil_binary() + "' " + args + " 2>'" + err_path + "'";
  RunResult run;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return run;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) run.out.append(buf, n);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.err = samples::file_bytes(err_path);
  return run;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

bool contains(const std::string& text, const std::string& needle) { return text.find(needle) != std::string::npos; }

// 120 steps of 4 cameras at 60 Hz, a referee message and one bad wrapper.
std::string capture_log(const std::string& name, std::uint64_t* garbage_at) {
  auto records = samples::capture_records(120, 4, 2);
  *garbage_at = log::kFileHeaderSize;
  for (const auto& r : records) *garbage_at += log::kRecordHeaderSize + r.payload.size();
  records.push_back({records.back().receive_time_ns + 1, 4, "\xff\xff"});
  records.push_back({records.back().receive_time_ns + 1, 3, "referee"});
  const auto path = testing::temp_file("cmd_log", name);
  samples::write_records(path, records);
  return path;
}

// A copy of `path` without its last `bytes` bytes.
std::string cut_copy(const std::string& path, std::size_t bytes) {
  std::string data = samples::file_bytes(path);
  data.resize(data.size() - bytes);
  const std::string cut = path + ".cut";
  samples::write_file_bytes(cut, data);
  return cut;
}

TEST(CmdLog, InfoText) {
  std::uint64_t garbage_at = 0;
  const auto path = capture_log("info.log", &garbage_at);
  const RunResult run = run_vigil("log info '" + path + "'");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(contains(run.out, "records: 482\n")) << run.out;
  EXPECT_TRUE(contains(run.out, "  3  SSL_REFBOX_2013          1\n")) << run.out;
  EXPECT_TRUE(contains(run.out, "  4  SSL_VISION_2014          481\n")) << run.out;
  EXPECT_TRUE(contains(run.out, "vision detections: 480 packets from 4 cameras\n")) << run.out;
  for (int c = 0; c < 4; ++c) {
    EXPECT_TRUE(contains(run.out, "  camera " + std::to_string(c) +
                                      ": 120 packets, frames 0..119 (0 skipped), 60.00 Hz (median frame interval "
                                      "16.667 ms)\n"))
        << run.out;
  }
  EXPECT_TRUE(contains(run.out, "t_capture: 0.000000 s .. 1.983333 s (1.983 s)\n")) << run.out;
  EXPECT_TRUE(contains(run.out, "geometry: 4 packets, 16 camera calibrations for 4 cameras (0, 1, 2, 3), 2 ball models\n"))
      << run.out;
  EXPECT_TRUE(contains(run.out, "undecodable payloads: 1 (first at byte " + std::to_string(garbage_at) + ")\n"))
      << run.out;
  EXPECT_TRUE(contains(run.out, "index: no index\n")) << run.out;
  EXPECT_TRUE(contains(run.out, "problem: none, read to the end\n")) << run.out;
}

TEST(CmdLog, InfoJson) {
  std::uint64_t garbage_at = 0;
  const auto path = capture_log("info_json.log.gz", &garbage_at);
  const RunResult run = run_vigil("log info --json '" + path + "'");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  const json j = json::parse(run.out);
  EXPECT_EQ(j["compressed"], true);
  EXPECT_EQ(j["records"], 482);
  EXPECT_EQ(j["records_per_type"]["SSL_VISION_2014"], 481);
  EXPECT_EQ(j["detection_packets"], 480);
  ASSERT_EQ(j["cameras"].size(), 4u);
  EXPECT_EQ(j["cameras"][2]["camera_id"], 2);
  EXPECT_EQ(j["cameras"][2]["packets"], 120);
  EXPECT_NEAR(j["cameras"][2]["frame_rate_hz"].get<double>(), 60.0, 0.01);
  EXPECT_EQ(j["geometry"]["packets"], 4);
  EXPECT_EQ(j["geometry"]["calibrated_cameras"], json::array({0, 1, 2, 3}));
  EXPECT_EQ(j["geometry"]["straight_two_phase"]["k_switch"], 0.64);
  EXPECT_EQ(j["undecodable"], 1);
  EXPECT_EQ(j["first_undecodable_offset"], garbage_at);
  EXPECT_EQ(j["index"]["status"], "compressed");
  EXPECT_TRUE(j["problem"].is_null());
}

TEST(CmdLog, InfoOnATruncatedLogPrintsAllAndExits1) {
  std::uint64_t garbage_at = 0;
  const auto cut = cut_copy(capture_log("info_cut.log", &garbage_at), 3);  // inside "referee"
  const std::uint64_t at = garbage_at + log::kRecordHeaderSize + 2;
  const std::string message =
      "record at byte " + std::to_string(at) + ": payload of 7 bytes announced, file ends after 4";
  const RunResult run = run_vigil("log info '" + cut + "'");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_TRUE(contains(run.out, "records: 481\n")) << run.out;
  EXPECT_TRUE(contains(run.out, "problem: at byte " + std::to_string(at) + ": " + message + "\n")) << run.out;
  EXPECT_TRUE(contains(run.err, message)) << run.err;

  const RunResult json_run = run_vigil("log info --json '" + cut + "'");
  EXPECT_EQ(json_run.exit_code, 1);
  const json j = json::parse(json_run.out);
  EXPECT_EQ(j["problem"]["offset"], at);
  EXPECT_EQ(j["problem"]["message"], message);
}

TEST(CmdLog, CatOneLinePerRecord) {
  const auto records = samples::every_type_records();
  for (const std::string name : {"cat.log", "cat.log.gz"}) {
    SCOPED_TRACE(name);
    const auto path = testing::temp_file("cmd_log", name);
    samples::write_records(path, records);
    const RunResult run = run_vigil("log cat '" + path + "'");
    EXPECT_EQ(run.exit_code, 0) << run.err;
    const auto out = lines(run.out);
    ASSERT_EQ(out.size(), records.size()) << run.out;
    EXPECT_EQ(out[0], "16 1700000000.000000000 BLANK 0");
    const std::uint64_t second = 16 + 16 + 0;
    EXPECT_EQ(out[1], std::to_string(second) + " 1700000000.001000000 UNKNOWN 4");
    EXPECT_TRUE(contains(out[4], " 1700000000.004000000 SSL_VISION_2014 " + std::to_string(records[4].payload.size())))
        << out[4];
    EXPECT_TRUE(contains(out[5], " SSL_VISION_TRACKER_2020 ")) << out[5];
  }
}

TEST(CmdLog, CatTypeFilter) {
  const auto path = testing::temp_file("cmd_log", "cat_type.log");
  samples::write_records(path, samples::every_type_records(), {.write_index = true});
  const RunResult run = run_vigil("log cat '" + path + "' --type 4");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  const auto out = lines(run.out);
  ASSERT_EQ(out.size(), 2u) << run.out;
  for (const auto& line : out) EXPECT_TRUE(contains(line, " SSL_VISION_2014 ")) << line;
  const RunResult index = run_vigil("log cat '" + path + "' --type 6 --type 0");
  EXPECT_EQ(lines(index.out).size(), 2u) << index.out;
  EXPECT_TRUE(contains(index.out, " SSL_INDEX_2021 " + std::to_string(8 * 7 + 15))) << index.out;
}

TEST(CmdLog, CatJsonDecodesVisionAndTrackerMessages) {
  auto records = samples::every_type_records();
  records.push_back({5, 5, "\x0a"});  // a tracker packet cut inside its uuid
  const auto path = testing::temp_file("cmd_log", "cat_json.log");
  samples::write_records(path, records);
  const RunResult run = run_vigil("log cat --json '" + path + "'");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  const auto out = lines(run.out);
  ASSERT_EQ(out.size(), records.size()) << run.out;
  std::vector<json> j;
  for (const auto& line : out) j.push_back(json::parse(line));
  EXPECT_EQ(j[0]["offset"], 16);
  EXPECT_EQ(j[0]["type_name"], "BLANK");
  EXPECT_EQ(j[0]["size"], 0);
  EXPECT_FALSE(j[0].contains("message"));
  EXPECT_EQ(j[2]["message"]["geometry"]["field"]["field_length"], 6050);
  EXPECT_FALSE(j[3].contains("message"));
  EXPECT_FALSE(j[3].contains("error"));
  EXPECT_EQ(j[4]["receive_time_ns"], records[4].receive_time_ns);
  EXPECT_EQ(j[4]["message"]["detection"]["frame_number"], 100);
  EXPECT_EQ(j[4]["message"]["detection"]["robots_yellow"].size(), 8u);
  EXPECT_EQ(j[5]["message"]["tracked_frame"]["frame_number"], 42);
  EXPECT_EQ(j[6]["message"]["geometry"]["calib"].size(), 4u);
  EXPECT_FALSE(j[7].contains("message"));
  EXPECT_EQ(j[7]["error"], "payload of 1 bytes does not decode as vigil.tracked.TrackerWrapperPacket");
}

TEST(CmdLog, CatOnATruncatedLogPrintsTheGoodRecordsAndExits1) {
  const auto path = testing::temp_file("cmd_log", "cat_cut.log");
  const auto records = samples::every_type_records();
  samples::write_records(path, records);
  const auto cut = cut_copy(path, records.back().payload.size() + 10);  // inside the last header
  const RunResult run = run_vigil("log cat '" + cut + "'");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(lines(run.out).size(), records.size() - 1) << run.out;
  EXPECT_TRUE(contains(run.err, "16-byte record header expected, file ends after 6")) << run.err;
}

TEST(CmdLog, NotALogExits1) {
  const auto path = testing::temp_file("cmd_log", "text.txt");
  samples::write_file_bytes(path, "just some text, long enough\n");
  for (const std::string sub : {"info", "cat"}) {
    const RunResult run = run_vigil("log " + sub + " '" + path + "'");
    EXPECT_EQ(run.exit_code, 1);
    EXPECT_TRUE(contains(run.err, "vigil log " + sub + ": " + path + ": not an SSL log file")) << run.err;
    EXPECT_EQ(run.out, "");
  }
}

}  // namespace
}  // namespace vigil::cli
