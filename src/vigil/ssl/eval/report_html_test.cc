#include "vigil/ssl/eval/report_html.h"

#include <gtest/gtest.h>

#include <regex>

namespace vigil {
namespace {

TEST(ReportHtml, Base64OfTheRfc4648Vectors) {
  EXPECT_EQ(base64(""), "");
  EXPECT_EQ(base64("f"), "Zg==");
  EXPECT_EQ(base64("fo"), "Zm8=");
  EXPECT_EQ(base64("foo"), "Zm9v");
  EXPECT_EQ(base64("foob"), "Zm9vYg==");
  EXPECT_EQ(base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
  // Bytes above 127 must not be sign-extended.
  EXPECT_EQ(base64(std::string("\x89PNG", 4)), "iVBORw==");
}

TEST(ReportHtml, EscapesMarkup) { EXPECT_EQ(html_escape("a<b & \"c\">'"), "a&lt;b &amp; &quot;c&quot;&gt;&#39;"); }

TEST(ReportHtml, TablesFromTheJsonAndImagesEmbedded) {
  ReportPage page;
  page.title = "vigil report <match>";
  page.eval = nlohmann::json::parse(R"({"ball_position_m": {"n": 10, "rmse": 0.004, "mean": 0.003, "median": 0.0025,
      "p95": 0.008, "max": 0.02}, "primary_within_100mm_share": 0.9987,
      "ball_track_continuity": {"breaks_per_minute": 1.5, "breaks": 3},
      "reacquisition": {"losses": 4, "all_s": {"n": 3, "mean": 0.0421, "p95": 0.09, "max": 0.1}},
      "robot_identity": {"switches": 2}})");
  page.lost_frames = nlohmann::json::parse(R"({"runs": 5, "frames": 100, "scored_frames": 90, "shares": [
      {"share": 0.5, "deleted_frames": 50, "vigil": {"rmse_deleted_m": 0.02, "within_100mm": 0.99},
       "hold_last": {"rmse_deleted_m": 0.08, "within_100mm": null},
       "floor": {"rmse_deleted_m": 0.015, "within_100mm": 0.995}}]})");
  page.lost_frames_figures.push_back({"lost frames", std::string("\x89PNG", 4)});
  page.notices.push_back("no python");
  const std::string html = render_report_html(page);
  EXPECT_NE(html.find("<title>vigil report &lt;match&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("<td>4.00</td><td>3.00</td><td>2.50</td><td>8.00</td><td>20.00</td><td>10</td>"),
            std::string::npos);
  EXPECT_NE(html.find("99.87 %"), std::string::npos);
  EXPECT_NE(html.find("<td>1.50</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>42 ms</td>"), std::string::npos);
  // 0.08 / 0.02: hold-last is 4 times worse; the null share shows as "-".
  EXPECT_NE(html.find("<td>4.00x</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>99.0 %</td><td>-</td>"), std::string::npos);
  // The causal floor's columns come last.
  EXPECT_NE(html.find("<td>99.0 %</td><td>-</td><td>15.0 mm</td><td>99.5 %</td></tr>"), std::string::npos);
  EXPECT_NE(html.find("src=\"data:image/png;base64,iVBORw==\""), std::string::npos);
  EXPECT_NE(html.find("class=\"notice\">no python<"), std::string::npos);
  // Missing parts of the JSON render as "-" rather than failing.
  EXPECT_NE(html.find("robot position</td><td>mm</td><td>-</td>"), std::string::npos);
  // 10 frames not scored.
  EXPECT_NE(html.find("100 frames"), std::string::npos);
  EXPECT_NE(html.find("10 frames not scored"), std::string::npos);
}

}  // namespace
}  // namespace vigil
