#include "vgrip/stereo/stereo.hpp"

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

#include "vgrip/stereo/triangulator.hpp"

namespace vgrip {

const char* to_string(TriangulationMethod m) {
  switch (m) {
    case TriangulationMethod::Linear: return "linear_eq14";
    case TriangulationMethod::Midpoint: return "midpoint";
    case TriangulationMethod::Optimal: return "optimal_niter2";
  }
  return "?";
}

const char* to_string(TriangulationStatus s) {
  switch (s) {
    case TriangulationStatus::Ok: return "ok";
    case TriangulationStatus::UndistortFailed: return "undistortion did not converge";
    case TriangulationStatus::ParallelRays: return "rays (nearly) parallel";
    case TriangulationStatus::BehindCamera: return "point behind a camera";
    case TriangulationStatus::InvalidInput: return "invalid input";
  }
  return "?";
}

Mat3 triangulation_covariance(const StereoRig& rig, const Vec3& p_C1, double pixel_sigma) {
  Mat23 J1, J2;
  const Transform X_C2C1 = rig.X_C1C2.inverse();
  if (!rig.c1.project(p_C1, &J1) || !rig.c2.project(X_C2C1 * p_C1, &J2))
    throw std::invalid_argument("triangulation covariance: the point is behind a camera");
  Eigen::Matrix<double, 4, 3> J;
  J.topRows<2>() = J1;
  J.bottomRows<2>() = J2 * X_C2C1.linear();
  return pixel_sigma * pixel_sigma * (J.transpose() * J).inverse();
}

Mat3 essential_matrix(const Transform& X_C1C2) {
  const Transform X_C2C1 = X_C1C2.inverse();
  return skew(X_C2C1.translation()) * X_C2C1.linear();
}

Mat3 fundamental_matrix(const StereoRig& rig) {
  const Mat3 E = essential_matrix(rig.X_C1C2);
  return rig.c2.intr.K().inverse().transpose() * E * rig.c1.intr.K().inverse();
}

Eigen::Vector3d epipolar_line(const Mat3& F, const Vec2& u1) {
  Eigen::Vector3d l = F * Eigen::Vector3d(u1.x(), u1.y(), 1.0);
  const double n = l.head<2>().norm();
  return n > 0 ? Eigen::Vector3d(l / n) : l;
}

double sampson_distance(const Mat3& F, const Vec2& u1, const Vec2& u2) {
  const Eigen::Vector3d x1(u1.x(), u1.y(), 1.0), x2(u2.x(), u2.y(), 1.0);
  const Eigen::Vector3d Fx1 = F * x1, Ftx2 = F.transpose() * x2;
  const double e = x2.dot(Fx1);
  const double den = Fx1.head<2>().squaredNorm() + Ftx2.head<2>().squaredNorm();
  if (den <= 0) return std::abs(e) > 0 ? INFINITY : 0.0;
  return std::abs(e) / std::sqrt(den);
}

std::optional<Vec2> undistorted_pixel(const PinholeCamera& cam, const Vec2& px) {
  const auto xn = cam.undistort(px);
  if (!xn) return std::nullopt;
  return Vec2(cam.intr.fx * xn->x() + cam.intr.skew * xn->y() + cam.intr.cx, cam.intr.fy * xn->y() + cam.intr.cy);
}

std::optional<double> epipolar_error(const StereoRig& rig, const Vec2& px1, const Vec2& px2) {
  const auto u1 = undistorted_pixel(rig.c1, px1), u2 = undistorted_pixel(rig.c2, px2);
  if (!u1 || !u2) return std::nullopt;
  return sampson_distance(fundamental_matrix(rig), *u1, *u2);
}

StereoTriangulator::StereoTriangulator(const StereoRig& rig) : rig_(rig) {
  rig.c1.validate();
  rig.c2.validate();
  require_rotation(rig.X_C1C2.linear(), "X_C1C2 rotation");
  require_finite(rig.X_C1C2.translation(), "X_C1C2 translation");
  if (rig.X_C1C2.translation().norm() <= 0) throw std::invalid_argument("stereo rig: zero baseline");
  R_ = rig.X_C1C2.linear();
  t_ = rig.X_C1C2.translation();
  X_C2C1_ = rig.X_C1C2.inverse();
  K1_ = rig.c1.intr.K();
  K2_ = rig.c2.intr.K();
  K1inv_ = K1_.inverse();
  K2inv_ = K2_.inverse();
  F_ = K2inv_.transpose() * essential_matrix(rig.X_C1C2) * K1inv_;
}

Triangulation StereoTriangulator::from_pixels(const Vec2& px1, const Vec2& px2, const TriangulationOptions& opt) const {
  Triangulation out;
  if (!px1.allFinite() || !px2.allFinite()) return out;
  const auto xn1 = rig_.c1.undistort(px1), xn2 = rig_.c2.undistort(px2);
  if (!xn1 || !xn2) {
    out.status = TriangulationStatus::UndistortFailed;
    return out;
  }
  out = solve(*xn1, *xn2, opt);
  if (out.ok()) {
    const Vec3 p2 = X_C2C1_ * out.p_C1;
    out.reproj_err_px[0] = (*rig_.c1.project(out.p_C1) - px1).norm();
    out.reproj_err_px[1] = (*rig_.c2.project(p2) - px2).norm();
  }
  return out;
}

Triangulation StereoTriangulator::from_normalized(const Vec2& xn1, const Vec2& xn2,
                                                  const TriangulationOptions& opt) const {
  Triangulation out;
  if (!xn1.allFinite() || !xn2.allFinite()) return out;
  out = solve(xn1, xn2, opt);
  if (out.ok()) {
    const Vec3 p2 = X_C2C1_ * out.p_C1;
    out.reproj_err_px[0] = (out.p_C1.head<2>() / out.p_C1.z() - xn1).norm() * rig_.c1.intr.fx;
    out.reproj_err_px[1] = (p2.head<2>() / p2.z() - xn2).norm() * rig_.c2.intr.fx;
  }
  return out;
}

Triangulation StereoTriangulator::solve(const Vec2& xn1_in, const Vec2& xn2_in, const TriangulationOptions& opt) const {
  Triangulation out;
  Vec2 xn1 = xn1_in, xn2 = xn2_in;
  if (opt.method == TriangulationMethod::Optimal) {
    // Lindstrom (2010), niter2, in undistorted pixels; constraint x^T F x' = 0 with x = u2, x' = u1.
    const Eigen::Vector3d xp(K1_(0, 0) * xn1.x() + K1_(0, 1) * xn1.y() + K1_(0, 2), K1_(1, 1) * xn1.y() + K1_(1, 2), 1);
    const Eigen::Vector3d x(K2_(0, 0) * xn2.x() + K2_(0, 1) * xn2.y() + K2_(0, 2), K2_(1, 1) * xn2.y() + K2_(1, 2), 1);
    const Eigen::Matrix2d Et = F_.topLeftCorner<2, 2>();
    Vec2 n = (F_ * xp).head<2>();
    Vec2 np = (F_.transpose() * x).head<2>();
    const double a = n.dot(Et * np);
    const double b = 0.5 * (n.squaredNorm() + np.squaredNorm());
    const double c = x.dot(F_ * xp);
    const double d = std::sqrt(std::max(0.0, b * b - a * c));
    double lambda = (b + d) != 0 ? c / (b + d) : 0.0;
    Vec2 dx = lambda * n, dxp = lambda * np;
    n -= Et * dxp;
    np -= Et.transpose() * dx;
    const double nn = n.squaredNorm() + np.squaredNorm();
    if (nn > 0) lambda *= 2.0 * d / nn;
    dx = lambda * n;
    dxp = lambda * np;
    const Eigen::Vector3d u2(x.x() - dx.x(), x.y() - dx.y(), 1.0), u1(xp.x() - dxp.x(), xp.y() - dxp.y(), 1.0);
    xn1 = (K1inv_ * u1).head<2>();
    xn2 = (K2inv_ * u2).head<2>();
  }
  const Vec3 a1(xn1.x(), xn1.y(), 1.0);
  const Vec3 b = R_ * Vec3(xn2.x(), xn2.y(), 1.0);
  const Vec3 cr = a1.cross(b);
  out.ray_angle = std::atan2(cr.norm(), a1.dot(b));
  if (out.ray_angle < opt.min_ray_angle) {
    out.status = TriangulationStatus::ParallelRays;
    return out;
  }
  // Eq. (14): [a1, -b] [z1; z2] = t in the least-squares sense (2x2 normal equations).
  const double p = a1.dot(a1), q = a1.dot(b), r = b.dot(b), u = a1.dot(t_), w = b.dot(t_);
  const double det = p * r - q * q;
  const double z1 = (u * r - q * w) / det;
  const double z2 = (q * u - p * w) / det;
  out.depth[0] = z1;
  if (opt.method == TriangulationMethod::Midpoint) {
    out.p_C1 = 0.5 * (z1 * a1 + z2 * b + t_);
  } else {
    out.p_C1 = z1 * a1;
  }
  out.depth[1] = (X_C2C1_ * out.p_C1).z();
  if (!out.p_C1.allFinite()) {
    out.status = TriangulationStatus::ParallelRays;
    return out;
  }
  out.status = (z1 <= 0 || z2 <= 0 || out.depth[1] <= 0) ? TriangulationStatus::BehindCamera : TriangulationStatus::Ok;
  return out;
}

Triangulation triangulate(const StereoRig& rig, const Vec2& px1, const Vec2& px2, const TriangulationOptions& opt) {
  return StereoTriangulator(rig).from_pixels(px1, px2, opt);
}

Triangulation triangulate_normalized(const StereoRig& rig, const Vec2& xn1, const Vec2& xn2,
                                     const TriangulationOptions& opt) {
  return StereoTriangulator(rig).from_normalized(xn1, xn2, opt);
}

}  // namespace vgrip
