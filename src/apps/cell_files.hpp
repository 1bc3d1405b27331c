// What the node commands read from a cell's files: transforms given as 16 numbers, and the hand-eye
// frames of `vgrip calibrate hand-eye`'s calib.yaml.
#pragma once

#include <string>

#include "vgrip/geometry/transform.hpp"

namespace vgrip::apps {

/// 16 numbers, row-major 4x4, metres, separated by blanks.
Transform parse16(const std::string& text, const char* what);

/// key (X_FC1, X_FC2) of a calib.yaml written by `vgrip calibrate hand-eye`.
Transform hand_eye_from_file(const std::string& path, const std::string& key);

}  // namespace vgrip::apps
