// SE(3) exponential and logarithm: twists xi = (v, w) with the translation part first,
// for interpolation, pose errors and Gauss-Newton updates on poses.
#pragma once

#include <Eigen/Core>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

using Vec6 = Eigen::Matrix<double, 6, 1>;

/// exp of the twist (v, w): rotation exp(w), translation V(w) v.
Transform se3_exp(const Vec6& xi);
/// log of a rigid transform, inverse of se3_exp for rotation angles below pi.
Vec6 se3_log(const Transform& X);

/// Pose interpolation along the screw X_AB(t) = X_AB0 * exp(t * log(X_AB0^-1 X_AB1)).
Transform interpolate_screw(const Transform& X0, const Transform& X1, double t);

}  // namespace vgrip
