// `vigil eval --scenario`: simulate, track and score in one command; the
// scores must be those of `vigil sim` followed by `vigil eval --capture`.
#include "vigil/testing/child_process.h"
#include "vigil/testing/shared_data.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace vigil {
namespace {

using std::chrono::milliseconds;

std::string read_all(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(EvalCli, ScoresAScenarioInOneCommandAsSimThenEvalDoes) {
  const auto dir = testing::temp_dir("eval_cli");
  testing::Child one({testing::vigil_binary(), "eval", "--scenario", "passes", "--seed", "3", "--duration", "5",
                      "--work", (dir / "one").string(), "--json", (dir / "one.json").string()});
  ASSERT_EQ(one.wait_exit(milliseconds(60000)), 0) << one.output();
  EXPECT_NE(one.output().find("primary ball within 100 mm"), std::string::npos) << one.output();
  testing::Child sim({testing::vigil_binary(), "sim", "passes", "--seed", "3", "--duration", "5", "--out",
                      (dir / "two.log").string(), "--quiet"});
  ASSERT_EQ(sim.wait_exit(milliseconds(60000)), 0) << sim.output();
  testing::Child two({testing::vigil_binary(), "eval", "--capture", (dir / "two").string(), "--json",
                      (dir / "two.json").string()});
  ASSERT_EQ(two.wait_exit(milliseconds(60000)), 0) << two.output();
  const std::string a = read_all(dir / "one.json"), b = read_all(dir / "two.json");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
}

TEST(EvalCli, UnknownScenarioIsNamed) {
  testing::Child c({testing::vigil_binary(), "eval", "--scenario", "no-such-thing"});
  EXPECT_EQ(c.wait_exit(milliseconds(20000)), 1);
  EXPECT_NE(c.output().find("no-such-thing"), std::string::npos) << c.output();
}

}  // namespace
}  // namespace vigil
