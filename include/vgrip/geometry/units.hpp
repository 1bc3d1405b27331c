// Units at the edges: SI inside (metres, radians, seconds); degrees and millimetres only where a person or
// a vendor format wants them. The conversion constants and the pose-error measures reports print, once.
#pragma once

#include <cmath>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

inline constexpr double kDeg = M_PI / 180.0;        ///< radians per degree: angle_deg * kDeg is in radians
inline constexpr double kDegPerRad = 180.0 / M_PI;  ///< degrees per radian

/// How far apart the origins of A and B are, in mm.
inline double position_error_mm(const Transform& A, const Transform& B) {
  return (A.translation() - B.translation()).norm() * 1e3;
}
/// The angle of the rotation between A and B, in degrees.
inline double rotation_error_deg(const Transform& A, const Transform& B) {
  return rotation_distance(A.linear(), B.linear()) * 180 / M_PI;
}

}  // namespace vgrip
