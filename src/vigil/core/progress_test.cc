#include "vigil/core/progress.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

namespace vigil {
namespace {

TEST(ProgressMeter, PlainLinesOnePerTenthForLogs) {
  // 25 steps: the tenths are crossed at 3, 5, 8, 10, 13, 15, 18, 20, 23, 25.
  std::ostringstream out;
  ProgressMeter m("lost frames x", "runs", out, ProgressMeter::Style::kLines);
  for (std::size_t k = 1; k <= 25; ++k) m.update(k, 25);
  const std::string s = out.str();
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 10);
  EXPECT_EQ(s.find('\r'), std::string::npos);
  EXPECT_EQ(s.rfind("lost frames x:  12 % (3/25 runs", 0), 0u) << s;
  EXPECT_NE(s.find("100 % (25/25 runs"), std::string::npos) << s;
  // Nothing after the end, even if called again.
  m.update(25, 25);
  EXPECT_EQ(out.str(), s);
}

TEST(ProgressMeter, BarRedrawsInPlaceAndEndsTheLine) {
  std::ostringstream out;
  ProgressMeter m("sim", "runs", out, ProgressMeter::Style::kBar);
  for (std::size_t k = 1; k <= 4; ++k) m.update(k, 4);
  const std::string s = out.str();
  // The first draw and the last always happen; in between, at most 10 a second.
  EXPECT_GE(std::count(s.begin(), s.end(), '\r'), 2);
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 1);
  EXPECT_EQ(s.back(), '\n');
  EXPECT_NE(s.find("[##############################] 100 % (4/4 runs"), std::string::npos) << s;
}

TEST(ProgressMeter, OffWritesNothing) {
  std::ostringstream out;
  ProgressMeter m("x", "runs", out, ProgressMeter::Style::kOff);
  m.update(1, 2);
  m.update(2, 2);
  EXPECT_TRUE(out.str().empty());
}

}  // namespace
}  // namespace vigil
