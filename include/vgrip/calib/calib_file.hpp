// calib.yaml, the one file format of a calibrated rig: `vgrip calibrate hand-eye` writes it, the demo
// writes its cell's true frames in it, and the tracker, planner, simulator and station planner read it.
// Keys: method, eye_to_hand, the hand-eye frames (X_FC1, X_FC2; eye-to-hand X_RC1, X_RC2) and the
// target's pose (X_RT; eye-to-hand X_FT) as 16 numbers row-major in metres, every digit of a double,
// and the hand-eye frames again as KUKA text under `kuka` for the controller's tool data.
#pragma once

#include <string>

#include "vgrip/calib/rig_calibration.hpp"

namespace vgrip {

/// Writes c to path; with_target false leaves the target's pose out (a rig known without a board).
/// Throws std::runtime_error when the file cannot be written.
void save_calib_file(const RigCalibration& c, const std::string& path, bool with_target = true);

/// The frame `key` (X_FC1, X_RT, ...) of a calib.yaml, or of any YAML mapping of such 16-number frames.
/// Throws std::runtime_error naming the file and the key on anything missing or malformed.
Transform load_calib_frame(const std::string& path, const std::string& key);

}  // namespace vgrip
