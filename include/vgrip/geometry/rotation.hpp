// Rotation parameterisations a robot engineer meets: KUKA ZYX Euler A,B,C (eq. 10, both solution
// sets of eq. 16 and gimbal lock), unit quaternions (section 2.2, scalar first), axis-angle.
#pragma once

#include <array>
#include <Eigen/Core>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

/// ZYX Euler angles in radians, KUKA A (about Z), B (about Y'), C (about X''): R = Rz(A) Ry(B) Rx(C).
struct EulerZYX {
  double A = 0, B = 0, C = 0;
};

/// Both angle sets of eq. (16a-c) for one rotation. At gimbal lock (|r31| within tol of 1, B = -+90 deg)
/// only A -+ C is determined: solutions[0] puts it all in A (C = 0), solutions[1] all in C (A = 0).
struct EulerSolutions {
  std::array<EulerZYX, 2> solutions;
  bool gimbal_lock = false;
};

/// Eq. (10). Throws std::invalid_argument on non-finite angles.
Mat3 rotation_from_euler_zyx(const EulerZYX& e);

/// Eq. (16a-c): both sets, angles wrapped to (-pi, pi]. solutions[0] has |B| <= pi/2 (the one a KUKA
/// pendant shows). Gimbal lock is declared when cos(B) < gimbal_tol; nothing is divided by zero.
/// Throws std::invalid_argument unless R is a rotation.
EulerSolutions euler_zyx_from_rotation(const Mat3& R, double gimbal_tol = 1e-9);

/// Wraps an angle to (-pi, pi].
double wrap_angle(double a);

/// Unit quaternion, scalar first (w, x, y, z), as in the chapter's p = p0 + i p1 + j p2 + k p3.
struct Quaternion {
  double w = 1, x = 0, y = 0, z = 0;

  static Quaternion from_wxyz(const Eigen::Vector4d& v) { return {v[0], v[1], v[2], v[3]}; }
  Eigen::Vector4d wxyz() const { return {w, x, y, z}; }
  Eigen::Vector3d vec() const { return {x, y, z}; }

  double norm() const;
  Quaternion conjugate() const { return {w, -x, -y, -z}; }
  /// Scaled to unit norm; throws std::invalid_argument for a zero or non-finite quaternion.
  Quaternion normalized() const;
  /// Hamilton product p * q = (p0 q0 - p.q, p0 q + q0 p + p x q).
  Quaternion operator*(const Quaternion& q) const;
  /// Dot product p o q = sum of products of components.
  double dot(const Quaternion& q) const { return w * q.w + x * q.x + y * q.y + z * q.z; }
};

/// The chapter's P(p): p * q = P(p) q (q as a 4-vector, scalar first).
Eigen::Matrix4d quat_left_matrix(const Quaternion& p);
/// The chapter's P-bar(p): q * p = Pbar(p) q.
Eigen::Matrix4d quat_right_matrix(const Quaternion& p);

/// Rotates v by the unit quaternion p as p * (0, v) * p^*.
Vec3 quat_rotate(const Quaternion& p, const Vec3& v);

/// Rotation matrix of a quaternion (normalised first); throws on zero or non-finite input.
Mat3 rotation_from_quat(const Quaternion& q);

/// Quaternion of R by Shepperd's method (largest-pivot branch, stable near 180 deg), w >= 0.
/// Throws std::invalid_argument unless R is a rotation.
Quaternion quat_from_rotation(const Mat3& R);

/// Spherical linear interpolation on the shorter arc, t in [0, 1].
Quaternion slerp(const Quaternion& a, const Quaternion& b, double t);

/// Rotation vector (axis * angle, angle in [0, pi]) of R, stable at 0 and pi.
Vec3 rotation_log(const Mat3& R);
/// Rodrigues' formula: rotation of |w| radians about w / |w|.
Mat3 rotation_exp(const Vec3& w);

}  // namespace vgrip
