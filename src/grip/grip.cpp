#include "vgrip/grip/grip.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "vgrip/geometry/rotation.hpp"

namespace vgrip {

TaughtGrip TaughtGrip::from_robot_poses(const Transform& X_FC1, const Transform& X_FG, const Transform& X_RF_look,
                                        const Transform& X_RGb, const Transform& X_RGa) {
  TaughtGrip t;
  t.X_C1G = X_FC1.inverse() * X_FG;
  const Transform X_RG_look = X_RF_look * X_FG;
  t.X_GGb = X_RG_look.inverse() * X_RGb;
  t.X_GbGa = X_RGb.inverse() * X_RGa;
  return t;
}

namespace {
GripTargets targets(const TaughtGrip& taught, const Transform& X_GpGb, const Transform& X_RGp) {
  GripTargets out;
  out.X_GpGb = X_GpGb;
  out.X_RGb = X_RGp * X_GpGb;
  out.X_RGa = out.X_RGb * taught.X_GbGa;
  return out;
}
}  // namespace

GripTargets grip_exterior(const TaughtGrip& taught, const Transform& X_C1pW, const Transform& X_RGp) {
  require_rotation(X_C1pW.linear(), "X_C1pW rotation", 1e-6);
  require_finite(X_C1pW.translation(), "X_C1pW translation");
  const Transform X_GpC1p = taught.X_C1G.inverse();  // rigid camera mount: X_GpC1p = X_GC1
  const Transform X_WC1 = taught.X_C1W.inverse();
  return targets(taught, X_GpC1p * X_C1pW * X_WC1 * taught.X_C1G * taught.X_GGb, X_RGp);
}

GripTargets grip_relative(const TaughtGrip& taught, const Transform& X_C1C1p, const Transform& X_RGp) {
  require_rotation(X_C1C1p.linear(), "X_C1C1p rotation", 1e-6);
  require_finite(X_C1C1p.translation(), "X_C1C1p translation");
  const Transform X_GpC1p = taught.X_C1G.inverse();
  const Transform X_C1pC1 = X_C1C1p.inverse();
  return targets(taught, X_GpC1p * X_C1pC1 * taught.X_C1G * taught.X_GGb, X_RGp);
}

RelativeGrip grip_relative(const TaughtGrip& taught, const std::vector<Vec3>& p_C1p, const Transform& X_RGp,
                           const AbsoluteOrientationOptions& opt) {
  RelativeGrip out;
  // p_C1 = X_C1C1p * p_C1p: the same physical points, taught and now.
  out.camera_motion = absolute_orientation(taught.p_C1, p_C1p, opt);
  if (out.ok()) out.targets = grip_relative(taught, out.camera_motion.X, X_RGp);
  return out;
}

PlanarMotion planar_motion(const Transform& D_R, const Vec3& n_R, const Vec3& pivot_R) {
  require_finite(D_R.matrix(), "D_R");
  if (!n_R.allFinite() || std::abs(n_R.norm() - 1) > 1e-6)
    throw std::invalid_argument("planar motion: the plane's normal must be a unit vector");
  // Swing-twist: q = q_swing * q_twist with q_twist = (w, (v . n) n) normalised, the turn about n.
  const Quaternion q = quat_from_rotation(D_R.linear());
  const double w = q.w, along = q.vec().dot(n_R);
  const double turn = std::hypot(w, along) > 1e-12 ? 2 * std::atan2(along, w) : 0.0;  // a half-turn swing: no twist
  PlanarMotion out;
  const Mat3 R = rotation_exp(turn * n_R);
  out.tilt_rad = rotation_distance(D_R.linear(), R);
  const Vec3 moved = D_R * pivot_R;
  out.height_m = n_R.dot(moved - pivot_R);
  out.D_R = make_transform(R, moved - out.height_m * n_R - R * pivot_R);
  return out;
}

std::vector<Transform> lin_path(const Transform& X_RA, const Transform& X_RB, double step_m, double step_rad) {
  if (!(step_m > 0) || !(step_rad > 0))
    throw std::invalid_argument("LIN path: steps must be positive, got step_m=" + std::to_string(step_m) +
                                " step_rad=" + std::to_string(step_rad));
  const double dist = (X_RB.translation() - X_RA.translation()).norm();
  const double angle = rotation_distance(X_RA.linear(), X_RB.linear());
  const int n = std::max(1, static_cast<int>(std::ceil(std::max(dist / step_m, angle / step_rad) - 1e-12)));
  const Quaternion qa = quat_from_rotation(X_RA.linear()), qb = quat_from_rotation(X_RB.linear());
  std::vector<Transform> path;
  path.reserve(static_cast<std::size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    Transform X = Transform::Identity();
    X.linear() = rotation_from_quat(slerp(qa, qb, t));
    X.translation() = (1 - t) * X_RA.translation() + t * X_RB.translation();
    path.push_back(X);
  }
  path.back() = X_RB;  // exact end
  return path;
}

GripMotion grip_motion(const GripTargets& t, double lin_step_m, double lin_step_rad) {
  return {t.X_RGb, lin_path(t.X_RGb, t.X_RGa, lin_step_m, lin_step_rad)};
}

}  // namespace vgrip
