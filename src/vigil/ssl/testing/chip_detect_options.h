// Test helper shared by the chip fit and chip stage tests.
#pragma once

#include "vigil/ssl/filters/chip_fit.h"

namespace vigil::testing {

/// The chip test's options before the kicked floor hypothesis (chip_fit.h,
/// fit_kicked_slide): fit_rolling as the floor, as many sightings with a
/// launch point as without, vz as many sigmas above zero: the baseline the
/// tests compare the new options against.
inline ChipDetectOptions options_before_kicked_floor() {
  ChipDetectOptions d;
  d.kicked_floor = false;
  d.min_sightings_launched = d.min_sightings;
  d.min_vz_sigmas_launched = d.min_vz_sigmas;
  return d;
}

}  // namespace vigil::testing
