// libFuzzer: impacts files (CSV), as `vigil stereo --impacts` reads them.
#include "vigil/core/testing/fuzz_input.h"
#include "vigil/stereo/sources/impacts_file.h"

#include <cstdint>
#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vigil::testing::fuzz_file(data, size, ".csv");
  try {
    const vigil::ImpactsFile f = vigil::read_impacts_file(path);
    (void)f;
  } catch (const std::runtime_error&) {
  }
  return 0;
}
