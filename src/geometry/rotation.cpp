#include "vgrip/geometry/rotation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace vgrip {

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

Mat3 rotation_from_euler_zyx(const EulerZYX& e) {
  if (!std::isfinite(e.A) || !std::isfinite(e.B) || !std::isfinite(e.C))
    throw std::invalid_argument("Euler angles are not finite: A=" + std::to_string(e.A) +
                                " B=" + std::to_string(e.B) + " C=" + std::to_string(e.C));
  const double ca = std::cos(e.A), sa = std::sin(e.A);
  const double cb = std::cos(e.B), sb = std::sin(e.B);
  const double cc = std::cos(e.C), sc = std::sin(e.C);
  Mat3 R;
  R << ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc,  //
      sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc,   //
      -sb, cb * sc, cb * cc;
  return R;
}

EulerSolutions euler_zyx_from_rotation(const Mat3& R, double gimbal_tol) {
  require_rotation(R, "rotation for Euler angles", 1e-6);
  EulerSolutions out;
  // cos(B) from the first column is better conditioned than sqrt(1 - r31^2) near B = +-90 deg.
  const double cb = std::hypot(R(0, 0), R(1, 0));
  if (cb < gimbal_tol) {
    out.gimbal_lock = true;
    if (R(2, 0) < 0) {  // B = +90 deg: r12 = sin(C - A), r22 = cos(C - A)
      const double c_minus_a = std::atan2(R(0, 1), R(1, 1));
      out.solutions[0] = {wrap_angle(-c_minus_a), M_PI / 2, 0.0};
      out.solutions[1] = {0.0, M_PI / 2, wrap_angle(c_minus_a)};
    } else {  // B = -90 deg: r12 = -sin(A + C), r22 = cos(A + C)
      const double a_plus_c = std::atan2(-R(0, 1), R(1, 1));
      out.solutions[0] = {wrap_angle(a_plus_c), -M_PI / 2, 0.0};
      out.solutions[1] = {0.0, -M_PI / 2, wrap_angle(a_plus_c)};
    }
    return out;
  }
  // Eq. (16a): B2 = -asin(r31) written as atan2 for accuracy; B1 = pi - B2 (= pi + asin(r31)).
  const double b2 = std::atan2(-R(2, 0), cb);
  const double b1 = wrap_angle(M_PI - b2);
  // Eq. (16b-c): the division by cos(B) only carries its sign into atan2.
  const double s1 = std::cos(b1) < 0 ? -1.0 : 1.0;  // cos(B2) > 0 always
  out.solutions[0] = {std::atan2(R(1, 0), R(0, 0)), b2, std::atan2(R(2, 1), R(2, 2))};
  out.solutions[1] = {std::atan2(s1 * R(1, 0), s1 * R(0, 0)), b1, std::atan2(s1 * R(2, 1), s1 * R(2, 2))};
  return out;
}

double Quaternion::norm() const { return std::sqrt(w * w + x * x + y * y + z * z); }

Quaternion Quaternion::normalized() const {
  const double n = norm();
  if (!std::isfinite(n) || n < 1e-300)
    throw std::invalid_argument("quaternion cannot be normalised: norm " + std::to_string(n));
  return {w / n, x / n, y / n, z / n};
}

Quaternion Quaternion::operator*(const Quaternion& q) const {
  return {w * q.w - x * q.x - y * q.y - z * q.z,  //
          w * q.x + x * q.w + y * q.z - z * q.y,  //
          w * q.y - x * q.z + y * q.w + z * q.x,  //
          w * q.z + x * q.y - y * q.x + z * q.w};
}

Eigen::Matrix4d quat_left_matrix(const Quaternion& p) {
  Eigen::Matrix4d P;
  P << p.w, -p.x, -p.y, -p.z,  //
      p.x, p.w, -p.z, p.y,     //
      p.y, p.z, p.w, -p.x,     //
      p.z, -p.y, p.x, p.w;
  return P;
}

Eigen::Matrix4d quat_right_matrix(const Quaternion& p) {
  Eigen::Matrix4d P;
  P << p.w, -p.x, -p.y, -p.z,  //
      p.x, p.w, p.z, -p.y,     //
      p.y, -p.z, p.w, p.x,     //
      p.z, p.y, -p.x, p.w;
  return P;
}

Vec3 quat_rotate(const Quaternion& p, const Vec3& v) {
  const Quaternion r = p * Quaternion{0.0, v.x(), v.y(), v.z()} * p.conjugate();
  return r.vec();
}

Mat3 rotation_from_quat(const Quaternion& q_in) {
  const Quaternion q = q_in.normalized();
  const double w = q.w, x = q.x, y = q.y, z = q.z;
  Mat3 R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

Quaternion quat_from_rotation(const Mat3& R) {
  require_rotation(R, "rotation for quaternion", 1e-6);
  const double tr = R.trace();
  Quaternion q;
  // Shepperd: pick the largest of 4w^2, 4x^2, 4y^2, 4z^2 as the pivot.
  if (tr >= R(0, 0) && tr >= R(1, 1) && tr >= R(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + tr);
    q = {0.25 * s, (R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s};
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + R(0, 0) - R(1, 1) - R(2, 2));
    q = {(R(2, 1) - R(1, 2)) / s, 0.25 * s, (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s};
  } else if (R(1, 1) >= R(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + R(1, 1) - R(0, 0) - R(2, 2));
    q = {(R(0, 2) - R(2, 0)) / s, (R(0, 1) + R(1, 0)) / s, 0.25 * s, (R(1, 2) + R(2, 1)) / s};
  } else {
    const double s = 2.0 * std::sqrt(1.0 + R(2, 2) - R(0, 0) - R(1, 1));
    q = {(R(1, 0) - R(0, 1)) / s, (R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, 0.25 * s};
  }
  if (q.w < 0) q = {-q.w, -q.x, -q.y, -q.z};
  return q.normalized();
}

Quaternion slerp(const Quaternion& a_in, const Quaternion& b_in, double t) {
  const Quaternion a = a_in.normalized();
  Quaternion b = b_in.normalized();
  double d = a.dot(b);
  if (d < 0) {
    b = {-b.w, -b.x, -b.y, -b.z};
    d = -d;
  }
  if (d > 1.0 - 1e-12) {  // nearly equal: linear is exact to rounding
    return Quaternion{a.w + t * (b.w - a.w), a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.z + t * (b.z - a.z)}
        .normalized();
  }
  const double th = std::acos(std::min(1.0, d));
  const double sa = std::sin((1 - t) * th) / std::sin(th), sb = std::sin(t * th) / std::sin(th);
  return Quaternion{sa * a.w + sb * b.w, sa * a.x + sb * b.x, sa * a.y + sb * b.y, sa * a.z + sb * b.z}.normalized();
}

Vec3 rotation_log(const Mat3& R) {
  // Through the quaternion: angle = 2 atan2(|v|, w) is accurate everywhere, including 0 and pi.
  const Quaternion q = quat_from_rotation(R);
  const Vec3 v = q.vec();
  const double sn = v.norm();
  if (sn < 1e-300) return Vec3::Zero();
  const double angle = 2.0 * std::atan2(sn, q.w);
  return v * (angle / sn);
}

Mat3 rotation_exp(const Vec3& w) {
  require_finite(w, "rotation vector");
  const double th = w.norm();
  if (th < 1e-300) return Mat3::Identity();
  const double h = 0.5 * th;
  const Vec3 v = w * (std::sin(h) / th);
  return rotation_from_quat({std::cos(h), v.x(), v.y(), v.z()});
}

}  // namespace vgrip
