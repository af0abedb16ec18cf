// What a new user sees when they mistype: the unknown word, the nearest
// command, and exit code 2 (misuse), from both binaries.
#include "vigil/core/testing/child_process.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

namespace vigil {
namespace {

using std::chrono::milliseconds;

TEST(CliMessages, AnUnknownCommandIsNamedWithTheNearestOne) {
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::string vigil = testing::vigil_binary();
  const std::string stereo = vigil + "-stereo";
  for (const Case& c : {Case{{vigil, "frobnicate"}, "'frobnicate' is not a command; `vigil --help` lists them"},
                        Case{{vigil, "repaly", "x.log"}, "(did you mean 'replay'?)"},
                        Case{{vigil, "sevre"}, "(did you mean 'serve'?)"},
                        Case{{stereo, "stereoo"}, "(did you mean 'stereo'?)"}}) {
    testing::Child child(c.args);
    EXPECT_EQ(child.wait_exit(milliseconds(10000)), 2) << child.output();
    EXPECT_NE(child.output().find(c.says), std::string::npos) << child.output();
  }
}

}  // namespace
}  // namespace vigil
