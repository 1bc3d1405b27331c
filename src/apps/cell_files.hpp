// Transforms given on the command line as 16 numbers (a calib.yaml's frames: vgrip/calib/calib_file.hpp),
// and the cell's description read from a cell's files (what `vgrip view --cell` and `vgrip planner run --cell` read).
#pragma once

#include <string>

#include "vgrip/geometry/transform.hpp"
#include "vgrip/msgs/cell.hpp"

namespace vgrip::apps {

/// 16 numbers, row-major 4x4, metres, separated by blanks.
Transform parse16(const std::string& text, const char* what);

/// The cell's description from DIR's camera1.yaml, camera2.yaml, hand_eye.yaml (X_FC1, X_FC2), taught_cell.yaml
/// (X_FG, the taught Gb and Ga in the part frame), tracker.yaml (part-size) and belt.yaml, as the demo writes
/// them. Each file is optional: what is missing is left out, said on stderr by `who`. "" : the defaults.
msgs::CellDescription load_cell_files(const std::string& dir, const std::string& who);

}  // namespace vgrip::apps
