// libFuzzer: rig files (OpenCV FileStorage YAML), as `vigil stereo --rig`
// reads them: any problem is an error naming the camera and the key.
#include "vigil/core/testing/fuzz_input.h"
#include "vigil/stereo/sources/rig_file.h"

#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vigil::testing::fuzz_file(data, size, ".yaml");
  const vigil::RigFileResult r = vigil::read_rig_file(path);
  (void)r;
  return 0;
}
