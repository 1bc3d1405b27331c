#include "vgrip/camera/camera.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vgrip {

Mat3 Intrinsics::K() const {
  Mat3 K;
  K << fx, skew, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

Intrinsics Intrinsics::from_K(const Mat3& K) {
  require_finite(K, "camera matrix K");
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1)
    throw std::invalid_argument("camera matrix K must be upper triangular with K(2,2) = 1");
  return {K(0, 0), K(1, 1), K(0, 1), K(0, 2), K(1, 2)};
}

Vec2 distort(const Distortion& d, const Vec2& xn, Eigen::Matrix2d* J) {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double rad = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const Vec2 out(x * rad + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x),
                 y * rad + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y);
  if (J) {
    const double drad_dr2 = d.k1 + r2 * (2 * d.k2 + 3 * d.k3 * r2);
    const double drad_dx = 2 * x * drad_dr2, drad_dy = 2 * y * drad_dr2;
    (*J)(0, 0) = rad + x * drad_dx + 2 * d.p1 * y + 6 * d.p2 * x;
    (*J)(0, 1) = x * drad_dy + 2 * d.p1 * x + 2 * d.p2 * y;
    (*J)(1, 0) = y * drad_dx + 2 * d.p1 * x + 2 * d.p2 * y;
    (*J)(1, 1) = rad + y * drad_dy + 6 * d.p1 * y + 2 * d.p2 * x;
  }
  return out;
}

UndistortResult undistort_normalized(const Distortion& d, const Vec2& xd, const UndistortOptions& opt) {
  UndistortResult res;
  if (!xd.allFinite()) return res;
  res.xn = xd;
  if (d.is_zero()) {
    res.converged = true;
    return res;
  }
  Eigen::Matrix2d J;
  Vec2 err = distort(d, res.xn, &J) - xd;
  double e = err.norm();
  for (res.iterations = 0; res.iterations < opt.max_iterations && e > opt.tolerance; ++res.iterations) {
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) break;  // distortion folds over here
    const Vec2 step = J.inverse() * err;
    // Step halving keeps Gauss-Newton from leaving the region where the model is invertible.
    double t = 1.0;
    Vec2 cand;
    Eigen::Matrix2d Jc;
    double ec = 0;
    for (int k = 0; k < 8; ++k, t *= 0.5) {
      cand = res.xn - t * step;
      const Vec2 errc = distort(d, cand, &Jc) - xd;
      ec = errc.norm();
      if (ec < e) {
        err = errc;
        break;
      }
    }
    if (!(ec < e)) break;
    res.xn = cand;
    J = Jc;
    e = ec;
  }
  res.residual = e;
  // A root where the Jacobian has turned over (an eigenvalue <= 0: det <= 0, or det > 0 with both
  // negative, trace < 0) lies beyond the fold of the distortion: the lens images nothing there.
  res.converged = std::isfinite(e) && e <= opt.tolerance && J.determinant() > 0 && J.trace() > 0;
  return res;
}

std::optional<Vec2> PinholeCamera::project(const Vec3& p_C, Mat23* J) const {
  require_finite(p_C, "point to project");
  if (p_C.z() <= 0) return std::nullopt;
  const double iz = 1.0 / p_C.z();
  const Vec2 xn(p_C.x() * iz, p_C.y() * iz);
  Eigen::Matrix2d Jd;
  const Vec2 xd = distort(dist, xn, J ? &Jd : nullptr);
  if (J) {
    Eigen::Matrix2d Kp;
    Kp << intr.fx, intr.skew, 0, intr.fy;
    Mat23 Jn;
    Jn << iz, 0, -xn.x() * iz, 0, iz, -xn.y() * iz;
    *J = Kp * Jd * Jn;
  }
  return Vec2(intr.fx * xd.x() + intr.skew * xd.y() + intr.cx, intr.fy * xd.y() + intr.cy);
}

Vec2 PinholeCamera::pixel_from_normalized(const Vec2& xn) const {
  const Vec2 xd = distort(dist, xn);
  return {intr.fx * xd.x() + intr.skew * xd.y() + intr.cx, intr.fy * xd.y() + intr.cy};
}

Vec2 PinholeCamera::distorted_normalized_from_pixel(const Vec2& px) const {
  const double yd = (px.y() - intr.cy) / intr.fy;
  return {(px.x() - intr.cx - intr.skew * yd) / intr.fx, yd};
}

UndistortResult PinholeCamera::undistort_detailed(const Vec2& px, const UndistortOptions& opt) const {
  return undistort_normalized(dist, distorted_normalized_from_pixel(px), opt);
}

std::optional<Vec2> PinholeCamera::undistort(const Vec2& px, const UndistortOptions& opt) const {
  const UndistortResult r = undistort_detailed(px, opt);
  if (!r.converged) return std::nullopt;
  return r.xn;
}

std::optional<Vec3> PinholeCamera::ray(const Vec2& px) const {
  const auto xn = undistort(px);
  if (!xn) return std::nullopt;
  return Vec3(xn->x(), xn->y(), 1.0).normalized();
}

bool PinholeCamera::in_image(const Vec2& px, double margin) const {
  return px.x() >= -0.5 + margin && px.y() >= -0.5 + margin && px.x() <= width - 0.5 - margin &&
         px.y() <= height - 0.5 - margin;
}

void PinholeCamera::validate() const {
  auto bad = [](const std::string& what) { throw std::invalid_argument("camera: " + what); };
  if (width <= 0 || height <= 0)
    bad("image size must be positive, got " + std::to_string(width) + "x" + std::to_string(height));
  const double v[] = {intr.fx, intr.fy, intr.skew, intr.cx, intr.cy, dist.k1, dist.k2, dist.p1, dist.p2, dist.k3};
  for (double x : v)
    if (!std::isfinite(x)) bad("a parameter is not finite");
  if (intr.fx <= 0 || intr.fy <= 0)
    bad("focal lengths must be positive, got fx=" + std::to_string(intr.fx) + " fy=" + std::to_string(intr.fy));
}

double camera_constant_thin_lens(double f, double d) {
  if (!std::isfinite(f) || !std::isfinite(d) || f <= 0 || d <= f) {
    std::ostringstream os;
    os << "thin lens: need 0 < f < d, got f=" << f << " d=" << d;
    throw std::invalid_argument(os.str());
  }
  return f * d / (d - f);
}

}  // namespace vgrip
