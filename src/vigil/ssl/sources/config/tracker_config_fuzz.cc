// libFuzzer: tracker configs (YAML), as `--config` reads them: a bad file is
// an error that says what is wrong, never a crash or a silent bad option.
#include "vigil/core/testing/fuzz_input.h"
#include "vigil/ssl/sources/config/tracker_config.h"
#include "vigil/ssl/world/tracker.h"

#include <cstdint>
#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vigil::testing::fuzz_file(data, size, ".yaml");
  try {
    const vigil::TrackerOptions o = vigil::load_tracker_options(path);
    vigil::Tracker tracker(o);  // what loaded must be usable
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
