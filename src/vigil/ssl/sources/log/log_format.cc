#include "vigil/ssl/sources/log/log_format.h"

namespace vigil::log {

std::string_view message_type_name(std::int32_t type) {
  switch (type) {
    case 0: return "BLANK";
    case 1: return "UNKNOWN";
    case 2: return "SSL_VISION_2010";
    case 3: return "SSL_REFBOX_2013";
    case 4: return "SSL_VISION_2014";
    case 5: return "SSL_VISION_TRACKER_2020";
    case 6: return "SSL_INDEX_2021";
    default: return "TYPE_OTHER";
  }
}

}  // namespace vigil::log
