// Test helpers for data that lives outside the repository: the real
// captures in ../shared/data (never copied into the repo) and the vigil
// binary built beside the tests.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

namespace vigil::testing {

/// ../shared/data beside the checkout, or $VIGIL_SHARED_DATA when set.
inline std::filesystem::path shared_data_dir() {
  if (const char* env = std::getenv("VIGIL_SHARED_DATA")) return env;
  return VIGIL_SHARED_DATA_DIR;
}

/// The path of one shared file, or "" when it is absent.
inline std::filesystem::path shared_file(const std::string& relative) {
  auto p = shared_data_dir() / relative;
  return std::filesystem::exists(p) ? p : std::filesystem::path{};
}

/// The vigil executable built with these tests.
inline std::string vigil_binary() { return VIGIL_BINARY; }

/// The temporary folders this test process made, removed when it exits
/// (they hold rendered image sequences of hundreds of MB; left behind, a
/// few hundred test runs filled the disk). VIGIL_KEEP_TEST_FILES=1 keeps
/// them for a look after a failure.
class TempDirs {
 public:
  static TempDirs& instance() {
    static TempDirs dirs;
    return dirs;
  }
  void add(const std::filesystem::path& p) { paths_.push_back(p); }
  TempDirs(const TempDirs&) = delete;
  TempDirs& operator=(const TempDirs&) = delete;
  ~TempDirs() {
    if (const char* keep = std::getenv("VIGIL_KEEP_TEST_FILES"); keep && std::string(keep) == "1") return;
    for (const auto& p : paths_) {
      std::error_code ec;  // never throw from a destructor; a folder still in use stays
      std::filesystem::remove_all(p, ec);
    }
  }

 private:
  TempDirs() = default;
  std::vector<std::filesystem::path> paths_;
};

/// A fresh temporary folder for one test, removed when the test process
/// exits (TempDirs).
inline std::filesystem::path temp_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() /
           ("vigil_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(p);
  TempDirs::instance().add(p);
  return p;
}

/// A file called `file` in the temporary folder `folder` (temp_dir).
inline std::string temp_file(const std::string& folder, const std::string& file) {
  return (temp_dir(folder) / file).string();
}

}  // namespace vigil::testing

/// Skips the current test, saying which shared file is missing and why.
#define VIGIL_REQUIRE_SHARED(var, relative)                                              \
  const auto var = ::vigil::testing::shared_file((relative));                              \
  if (var.empty()) {                                                                      \
    GTEST_SKIP() << "shared data absent: " << (::vigil::testing::shared_data_dir() / (relative)) \
                 << " (set VIGIL_SHARED_DATA to the folder holding grsim/ and real/)";     \
  }
