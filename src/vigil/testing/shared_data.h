// Test helpers for data that lives outside the repository: the real
// captures in ../shared/data (never copied into the repo) and the vigil
// binary built beside the tests.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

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

/// A fresh temporary folder for one test, removed by nobody (tests are
/// small; the OS cleans /tmp).
inline std::filesystem::path temp_dir(const std::string& name) {
  auto p = std::filesystem::temp_directory_path() /
           ("vigil_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace vigil::testing

/// Skips the current test, saying which shared file is missing and why.
#define VIGIL_REQUIRE_SHARED(var, relative)                                              \
  const auto var = ::vigil::testing::shared_file((relative));                              \
  if (var.empty()) {                                                                      \
    GTEST_SKIP() << "shared data absent: " << (::vigil::testing::shared_data_dir() / (relative)) \
                 << " (set VIGIL_SHARED_DATA to the folder holding grsim/ and real/)";     \
  }
