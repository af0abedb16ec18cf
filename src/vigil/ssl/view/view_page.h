// The live view's page (page/index.html, compiled in by CMake so that the
// binary serves it with nothing beside it).
#pragma once

#include <string_view>

namespace vigil::view {

std::string_view view_page();

}  // namespace vigil::view
