#include "vgrip/pose/multiview.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "vgrip/geometry/se3.hpp"

namespace vgrip {

PnpResult refine_multiview(const std::vector<PoseView>& views, const Transform& X_RW0, double pixel_sigma,
                           int max_iterations) {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  PnpResult res;
  res.covariance.setZero();
  std::size_t n = 0;
  for (const PoseView& v : views) n += v.p_W.size();
  if (n < 3) {
    res.fit.status = FitStatus::TooFewPoints;
    res.fit.message = "multi-view pose needs at least 3 points";
    return res;
  }
  auto cost = [&](const Transform& X) {
    double c = 0;
    for (const PoseView& v : views)
      for (std::size_t i = 0; i < v.p_W.size(); ++i) {
        const auto u = v.camera->project(v.X_CR * (X * v.p_W[i]));
        c += u ? (*u - v.px[i]).squaredNorm() : 1e12;
      }
    return c;
  };
  Transform X = X_RW0;
  double c = cost(X), lambda = 1e-3;
  Mat6 H = Mat6::Zero();
  for (res.iterations = 0; res.iterations < max_iterations; ++res.iterations) {
    H.setZero();
    Vec6 g = Vec6::Zero();
    for (const PoseView& v : views)
      for (std::size_t i = 0; i < v.p_W.size(); ++i) {
        Mat23 Jp;
        const auto u = v.camera->project(v.X_CR * (X * v.p_W[i]), &Jp);
        if (!u) continue;
        Eigen::Matrix<double, 3, 6> Jx;  // d(p_C)/d(xi) for X * exp(xi)
        Jx.leftCols<3>() = v.X_CR.linear() * X.linear();
        Jx.rightCols<3>() = -v.X_CR.linear() * X.linear() * skew(v.p_W[i]);
        const Eigen::Matrix<double, 2, 6> J = Jp * Jx;
        H.noalias() += J.transpose() * J;
        g.noalias() += J.transpose() * (*u - v.px[i]);
      }
    bool improved = false, done = false;
    for (int k = 0; k < 10 && !improved; ++k) {
      Mat6 A = H;
      A.diagonal() *= 1.0 + lambda;
      const Vec6 step = A.ldlt().solve(-g);
      if (!step.allFinite()) break;
      const Transform Xn = X * se3_exp(step);
      const double cn = cost(Xn);
      if (cn < c) {
        done = step.norm() < 1e-12 || (c - cn) < 1e-14 * c;
        X = Xn;
        c = cn;
        lambda = std::max(1e-9, lambda * 0.3);
        improved = true;
      } else {
        lambda *= 10;
      }
    }
    if (!improved || done) break;
  }
  res.fit.X = X;
  res.fit.rms = std::sqrt(c / static_cast<double>(n));
  const double dof = 2.0 * static_cast<double>(n) - 6.0;
  const double s2 = pixel_sigma > 0 ? pixel_sigma * pixel_sigma : (dof > 0 ? c / dof : 0.0);
  Eigen::FullPivLU<Mat6> lu(H);
  if (lu.isInvertible()) res.covariance = s2 * lu.inverse();
  res.fit.status = c < 1e11 ? FitStatus::Ok : FitStatus::NoConvergence;
  if (!res.fit.ok()) res.fit.message = "a model point projects behind a camera";
  return res;
}

}  // namespace vgrip
