// Test helper shared by the chip filter and flight deceleration tests.
#pragma once

#include "vigil/ssl/filters/chip_filter.h"

namespace vigil::testing {

/// A chip filter in flight from x (position, velocity; m, m/s) at t = 0,
/// known to 1 cm and 1 cm/s per axis, for a ball of 21.5 mm radius.
inline ChipFilter flying_chip_filter(const ChipFilter::Vec6& x) {
  ChipFilter f;
  f.init_state(x, ChipFilter::Mat6::Identity() * 1e-4, 0.0, 0.0215);
  return f;
}

}  // namespace vigil::testing
