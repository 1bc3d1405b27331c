// Transforms given on the command line as 16 numbers (a calib.yaml's frames: vgrip/calib/calib_file.hpp).
#pragma once

#include <string>

#include "vgrip/geometry/transform.hpp"

namespace vgrip::apps {

/// 16 numbers, row-major 4x4, metres, separated by blanks.
Transform parse16(const std::string& text, const char* what);

}  // namespace vgrip::apps
