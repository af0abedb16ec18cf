// End to end through the CLI: `vigil report` on a short simulated scenario
// with few lost-frame runs must write one HTML page that needs nothing else
// (no external images, styles or scripts), carries the metrics, and embeds
// the plots when matplotlib is there; without it, the tables stay and the
// page says why the pictures are missing.
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <cctype>
#include <regex>
#include <sstream>

namespace vigil {
namespace {

using std::chrono::milliseconds;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t occurrences(const std::string& s, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = s.find(needle); p != std::string::npos; p = s.find(needle, p + 1)) ++n;
  return n;
}

bool matplotlib_available() {
  testing::Child py({"/usr/bin/python3", "-c", "import matplotlib"});
  return py.wait_exit(milliseconds(30000)) == 0;
}

// Every src= and href= points into the page itself, and nothing is loaded
// from elsewhere. (A plain scan: std::regex recurses per character and
// overflows the stack on a base64 image of some 100 kB.)
void expect_self_contained(const std::string& html) {
  std::string lower = html;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const std::string attr : {"src=", "href="}) {
    for (auto p = lower.find(attr); p != std::string::npos; p = lower.find(attr, p + 1)) {
      std::size_t v = p + attr.size();
      if (v < lower.size() && (lower[v] == '"' || lower[v] == '\'')) ++v;
      const std::string start = lower.substr(v, 5);
      EXPECT_TRUE(start == "data:" || start[0] == '#') << html.substr(p, 60);
    }
  }
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_EQ(html.find("url("), std::string::npos);
}

void expect_metrics(const std::string& html) {
  for (const char* s : {"Scores against the truth", "ball position without placements", "within 100 mm of the truth",
                        "breaks per minute", "Time to re-acquire", "identity switches", "Lost-frame experiment",
                        "hold-last RMSE"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  // One row per share, vigil and baseline side by side.
  EXPECT_TRUE(std::regex_search(html, std::regex(R"(<tr><td>50 %</td><td>[0-9]+</td><td>[0-9.]+ mm</td><td>[0-9.]+ mm</td>)")));
  EXPECT_NE(html.find("vigil experiment lost-frames --capture"), std::string::npos);  // how it was made
}

TEST(ReportCli, OnePageWithMetricsAndEmbeddedPlots) {
  const auto dir = testing::temp_dir("report_cli");
  const auto out = dir / "r.html";
  testing::Child report({testing::vigil_binary(), "report", "--scenario", "passes", "--seed", "3", "--duration", "4",
                         "--runs", "2", "--shares", "0,0.5", "--threads", "1", "--out", out.string()});
  ASSERT_EQ(report.wait_exit(milliseconds(240000)), 0) << report.output();
  // Not a terminal: the experiment's progress comes as plain lines.
  EXPECT_NE(report.output().find("100 % (4/4 runs"), std::string::npos) << report.output();
  EXPECT_NE(report.output().find("primary ball track breaks"), std::string::npos) << report.output();
  const std::string html = slurp(out);
  ASSERT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  expect_self_contained(html);
  expect_metrics(html);
  for (const char* f : {"passes.log", "passes.eval.json", "passes.lost_frames.csv", "passes.balls.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir / "r_files" / f)) << f;
  if (!matplotlib_available()) {
    EXPECT_NE(html.find("cannot import matplotlib"), std::string::npos);
    GTEST_SKIP() << "/usr/bin/python3 has no matplotlib: the embedded plots were not checked";
  }
  // Ball tracks, robot tracks, lost-frame curve: PNGs (base64 of the PNG
  // signature begins iVBORw0KGgo).
  EXPECT_EQ(occurrences(html, "src=\"data:image/png;base64,iVBORw0KGgo"), 3u);
  EXPECT_EQ(html.find("class=\"notice\""), std::string::npos);
}

TEST(ReportCli, WithoutMatplotlibTheTablesStayAndThePageSaysWhy) {
  const auto dir = testing::temp_dir("report_noplot");
  const auto out = dir / "r.html";
  testing::Child report({testing::vigil_binary(), "report", "--scenario", "passes", "--seed", "3", "--duration", "3",
                         "--runs", "1", "--shares", "0,0.5", "--python", "/nonexistent/python3", "--quiet", "--out",
                         out.string()});
  ASSERT_EQ(report.wait_exit(milliseconds(240000)), 0) << report.output();
  EXPECT_NE(report.output().find("report -> "), std::string::npos) << report.output();
  const std::string html = slurp(out);
  expect_self_contained(html);
  expect_metrics(html);
  EXPECT_NE(html.find("/nonexistent/python3 cannot import matplotlib"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
}

TEST(ReportCli, RefusesWithoutAScenarioOrCapture) {
  const auto dir = testing::temp_dir("report_args");
  testing::Child report({testing::vigil_binary(), "report", "--out", (dir / "r.html").string()});
  EXPECT_EQ(report.wait_exit(milliseconds(20000)), 2) << "misused";
  EXPECT_NE(report.output().find("give either --scenario NAME or --capture PREFIX"), std::string::npos) << report.output();
  EXPECT_FALSE(std::filesystem::exists(dir / "r.html"));
}

TEST(ReportCli, AFailedReportLeavesNoFolderBehind) {
  const auto dir = testing::temp_dir("report_fails");
  testing::Child report({testing::vigil_binary(), "report", "--capture", (dir / "no_such_capture").string(), "--out",
                         (dir / "r.html").string(), "--quiet"});
  EXPECT_EQ(report.wait_exit(milliseconds(20000)), 1) << report.output();
  EXPECT_FALSE(std::filesystem::exists(dir / "r.html"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r_files")) << "the data folder it made is gone again";
}

}  // namespace
}  // namespace vigil
