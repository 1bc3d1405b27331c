// Private to calib: rigid transforms as Ceres parameter blocks (angle-axis, then translation) and the
// pieces of the reprojection costs that the hand-eye bundle and the stereo station poses share.
#pragma once

#include <ceres/rotation.h>

#include "vgrip/camera/projection.hpp"
#include "vgrip/geometry/rotation.hpp"

namespace vgrip::calib_detail {

inline void to_params(const Transform& X, double* p) {
  const Vec3 w = rotation_log(X.linear());
  for (int i = 0; i < 3; ++i) p[i] = w[i], p[3 + i] = X.translation()[i];
}

inline Transform from_params(const double* p) { return make_transform(rotation_exp(Vec3(p[0], p[1], p[2])), Vec3(p[3], p[4], p[5])); }

/// out = X^-1 p for X given as a parameter block.
template <typename T>
void inverse_transform_point(const T* X, const T* p, T* out) {
  T d[3];
  for (int i = 0; i < 3; ++i) d[i] = p[i] - X[3 + i];
  const T mw[3] = {-X[0], -X[1], -X[2]};
  ceres::AngleAxisRotatePoint(mw, d, out);
}

/// The pixel of p_C less the measured one; false behind the camera.
template <typename T>
bool reprojection_residual(const Intrinsics& K, const Distortion& D, const T* p_C, const Vec2& uv, T* res) {
  if (!(p_C[2] > T(1e-6))) return false;
  T u[2];
  project_plumb_bob(K, D, p_C, u);
  res[0] = u[0] - T(uv.x());
  res[1] = u[1] - T(uv.y());
  return true;
}

}  // namespace vgrip::calib_detail
