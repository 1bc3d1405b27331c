// Pose files as ViSP users have them: a .pos file (ViSP's vpPoseVector: tx ty tz in metres, then
// theta-u in radians, whitespace-separated) or a 4x4 homogeneous matrix as 16 row-major numbers.
#pragma once

#include <string>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

/// 6 numbers: a pose vector; 16: a matrix (its last row 0 0 0 1, its rotation orthonormal within 1e-6).
/// std::runtime_error naming the file and what is wrong otherwise.
Transform load_pose_file(const std::string& path);

/// ViSP's pose vector of X (t, then theta-u), each with `digits` significant digits, comma-separated.
std::string visp_pose_vector_csv(const Transform& X, int digits = 9);

}  // namespace vgrip
