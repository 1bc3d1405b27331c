// Rigid transforms named by their frames: X_AB is the pose of frame B in frame A (the chapter's
// _A T^B), so X_AC = X_AB * X_BC. Validation helpers that name the offending value when they throw.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace vgrip {

using Transform = Eigen::Isometry3d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

/// Builds X_AB from R_AB and p_AB; throws std::invalid_argument if R is not a rotation.
Transform make_transform(const Mat3& R, const Vec3& p, const char* what = "R");

/// Builds a transform from a row-major 4x4 (16 numbers, last row 0 0 0 1); throws when it is not rigid.
Transform transform_from_row_major(const double* m16, const char* what = "matrix");

/// The 16 numbers of X, row-major.
void transform_to_row_major(const Transform& X, double* m16);

/// True when R is orthonormal with det +1 to within tol (max abs entry of R^T R - I, and |det - 1|).
bool is_rotation(const Mat3& R, double tol = 1e-9);

/// Throws std::invalid_argument naming `what` unless R is a finite rotation.
void require_rotation(const Mat3& R, const char* what, double tol = 1e-9);

/// Throws std::invalid_argument naming `what` unless every entry is finite.
void require_finite(const Eigen::Ref<const Eigen::MatrixXd>& m, const char* what);

/// Nearest rotation to M in the Frobenius norm (polar decomposition by SVD, det forced to +1).
Mat3 nearest_rotation(const Mat3& M);

/// Rotation angle of R_AB^T * R_AC in radians: the angular distance between two orientations.
double rotation_distance(const Mat3& R1, const Mat3& R2);

/// Skew-symmetric matrix [v]x with [v]x * w = v x w.
Mat3 skew(const Vec3& v);

}  // namespace vgrip
