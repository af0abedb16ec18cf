// For libFuzzer targets whose parser reads a file: the input bytes written
// to one temporary file per process (rewritten for every input), removed at
// exit.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace vigil::testing {

inline std::string fuzz_file(const std::uint8_t* data, std::size_t size, const std::string& suffix) {
  struct File {
    std::string path;
    explicit File(const std::string& s)
        : path((std::filesystem::temp_directory_path() / ("vigil_fuzz_" + std::to_string(::getpid()) + s)).string()) {}
    ~File() { std::remove(path.c_str()); }
  };
  static const File f(suffix);
  std::ofstream(f.path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                   static_cast<std::streamsize>(size));
  return f.path;
}

}  // namespace vigil::testing
