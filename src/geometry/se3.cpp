#include "vgrip/geometry/se3.hpp"

#include <cmath>

#include "vgrip/geometry/rotation.hpp"

namespace vgrip {

namespace {
// Left Jacobian V(w) of SO(3) and its inverse, with Taylor series near zero.
Mat3 left_jacobian(const Vec3& w) {
  const double th = w.norm();
  const Mat3 W = skew(w);
  if (th < 1e-5) return Mat3::Identity() + 0.5 * W + W * W / 6.0;
  const double th2 = th * th;
  return Mat3::Identity() + (1 - std::cos(th)) / th2 * W + (th - std::sin(th)) / (th2 * th) * W * W;
}

Mat3 left_jacobian_inverse(const Vec3& w) {
  const double th = w.norm();
  const Mat3 W = skew(w);
  if (th < 1e-5) return Mat3::Identity() - 0.5 * W + W * W / 12.0;
  const double half = 0.5 * th;
  const double c = (1.0 - half * std::cos(half) / std::sin(half)) / (th * th);
  return Mat3::Identity() - 0.5 * W + c * W * W;
}
}  // namespace

Transform se3_exp(const Vec6& xi) {
  require_finite(xi, "twist");
  const Vec3 v = xi.head<3>(), w = xi.tail<3>();
  Transform X = Transform::Identity();
  X.linear() = rotation_exp(w);
  X.translation() = left_jacobian(w) * v;
  return X;
}

Vec6 se3_log(const Transform& X) {
  const Vec3 w = rotation_log(X.linear());
  Vec6 xi;
  xi.head<3>() = left_jacobian_inverse(w) * X.translation();
  xi.tail<3>() = w;
  return xi;
}

Transform interpolate_screw(const Transform& X0, const Transform& X1, double t) {
  return X0 * se3_exp(t * se3_log(X0.inverse() * X1));
}

}  // namespace vgrip
