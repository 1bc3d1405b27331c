// Private to calib: rigid transforms as Ceres parameter blocks (angle-axis, then translation) and the
// pieces of the reprojection costs that the hand-eye bundle and the stereo station poses share.
#pragma once

#include <ceres/crs_matrix.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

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

/// The pixel of p_C less the measured one; false behind the camera. The camera either known
/// (Intrinsics, Distortion) or unknowns (k = fx fy skew cx cy, d = k1 k2 p1 p2 k3), as project_plumb_bob takes it.
template <typename Ki, typename Di, typename T>
bool reprojection_residual(const Ki& K, const Di& D, const T* p_C, const Vec2& uv, T* res) {
  if (!(p_C[2] > T(1e-6))) return false;
  T u[2];
  project_plumb_bob(K, D, p_C, u);
  res[0] = u[0] - T(uv.x());
  res[1] = u[1] - T(uv.y());
  return true;
}

/// A Jacobian from Problem::Evaluate as a dense matrix (the variance estimates and covariances invert J^T J).
inline Eigen::MatrixXd dense(const ceres::CRSMatrix& crs) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int i = 0; i < crs.num_rows; ++i)
    for (int k = crs.rows[i]; k < crs.rows[i + 1]; ++k) J(i, crs.cols[k]) = crs.values[k];
  return J;
}

}  // namespace vgrip::calib_detail
