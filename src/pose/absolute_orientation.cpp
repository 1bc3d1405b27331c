#include "vgrip/pose/absolute_orientation.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/pose/point_checks.hpp"

namespace vgrip {

const char* to_string(FitStatus s) {
  switch (s) {
    case FitStatus::Ok: return "ok";
    case FitStatus::TooFewPoints: return "too few points";
    case FitStatus::Degenerate: return "degenerate (collinear or coincident) points";
    case FitStatus::InvalidInput: return "invalid input";
    case FitStatus::NoConvergence: return "no convergence";
  }
  return "?";
}

const char* to_string(AbsoluteOrientationMethod m) {
  switch (m) {
    case AbsoluteOrientationMethod::Horn: return "horn";
    case AbsoluteOrientationMethod::Svd: return "svd";
    case AbsoluteOrientationMethod::ThreePoint: return "three_point";
  }
  return "?";
}

namespace {

Mat3 cross_covariance(const std::vector<Vec3>& p_A, const Vec3& cA, const std::vector<Vec3>& p_B, const Vec3& cB) {
  Mat3 S = Mat3::Zero();  // S(a, b) = sum of (p_B - cB)_a (p_A - cA)_b
  for (std::size_t i = 0; i < p_A.size(); ++i) S.noalias() += (p_B[i] - cB) * (p_A[i] - cA).transpose();
  return S;
}

// Horn's 4x4 symmetric N; its eigenvector of the largest eigenvalue is the quaternion of R.
Eigen::Matrix4d horn_matrix(const Mat3& S) {
  const double sxx = S(0, 0), sxy = S(0, 1), sxz = S(0, 2), syx = S(1, 0), syy = S(1, 1), syz = S(1, 2),
               szx = S(2, 0), szy = S(2, 1), szz = S(2, 2);
  Eigen::Matrix4d N;
  N << sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,  //
      syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,   //
      szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,  //
      sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz;
  return N;
}

double det3(const Eigen::Matrix4d& M, int skip_r, int skip_c) {
  int r[3], c[3];
  for (int i = 0, k = 0; i < 4; ++i)
    if (i != skip_r) r[k++] = i;
  for (int i = 0, k = 0; i < 4; ++i)
    if (i != skip_c) c[k++] = i;
  return M(r[0], c[0]) * (M(r[1], c[1]) * M(r[2], c[2]) - M(r[1], c[2]) * M(r[2], c[1])) -
         M(r[0], c[1]) * (M(r[1], c[0]) * M(r[2], c[2]) - M(r[1], c[2]) * M(r[2], c[0])) +
         M(r[0], c[2]) * (M(r[1], c[0]) * M(r[2], c[1]) - M(r[1], c[1]) * M(r[2], c[0]));
}

// Largest eigenpair of N without a general eigensolver (the approach of Theobald's QCP): Newton on
// the characteristic quartic det(N - l I) = l^4 + c2 l^2 + c1 l + c0 from an upper bound, then the
// eigenvector as the largest column of adj(N - l I), which is rank one at a simple eigenvalue. Falls
// back to the symmetric eigensolver when the top eigenvalue is (nearly) repeated.
Mat3 horn_rotation(const Mat3& S, double bound) {
  const Eigen::Matrix4d N = horn_matrix(S);
  const double c2 = -2.0 * S.squaredNorm(), c1 = -8.0 * S.determinant(), c0 = N.determinant();
  double l = bound;
  for (int it = 0; it < 50; ++it) {
    const double l2 = l * l;
    const double p = (l2 + c2) * l2 + c1 * l + c0, dp = 4 * l2 * l + 2 * c2 * l + c1;
    if (dp == 0) break;
    const double step = p / dp;
    l -= step;
    if (std::abs(step) <= 1e-13 * std::abs(l)) break;
  }
  Eigen::Matrix4d M = N;
  M.diagonal().array() -= l;
  Eigen::Vector4d best = Eigen::Vector4d::Zero();
  for (int c = 0; c < 4; ++c) {
    Eigen::Vector4d v;
    for (int r = 0; r < 4; ++r) v[r] = ((r + c) % 2 ? -1.0 : 1.0) * det3(M, c, r);  // column c of adj(M)
    if (v.squaredNorm() > best.squaredNorm()) best = v;
  }
  const double scale = std::max(1e-300, N.cwiseAbs().maxCoeff());
  if (!(best.norm() > 1e-9 * scale * scale * scale)) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(N);
    best = es.eigenvectors().col(3);
  }
  best.normalize();
  return rotation_from_quat({best[0], best[1], best[2], best[3]});
}

Mat3 svd_rotation(const Mat3& S) {
  Eigen::JacobiSVD<Mat3> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;  // reflection fix
  return svd.matrixV() * D * svd.matrixU().transpose();
}

// The chapter's 3-point form: a fourth point off the plane from the cross product, the 4x4 system
// T * [b1 b2 b3 b4; 1] = [a1 a2 a3 a4; 1] solved exactly, then re-orthonormalised (the chapter leaves
// the rotation non-orthogonal and says so; we project it back onto SO(3)). The cross product is scaled
// to the mean edge length in both frames alike so the system stays well conditioned.
bool three_point(const std::vector<Vec3>& p_A, const std::vector<Vec3>& p_B, Transform& X) {
  auto augmented = [](const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 u = (b - a).cross(c - a);
    const double L = 0.5 * ((b - a).norm() + (c - a).norm());
    Eigen::Matrix4d M;
    M.col(0) << a, 1;
    M.col(1) << b, 1;
    M.col(2) << c, 1;
    M.col(3) << a + L * u / u.norm(), 1;
    return M;
  };
  const Eigen::Matrix4d A = augmented(p_A[0], p_A[1], p_A[2]);
  const Eigen::Matrix4d B = augmented(p_B[0], p_B[1], p_B[2]);
  Eigen::FullPivLU<Eigen::Matrix4d> lu(B);
  if (!lu.isInvertible()) return false;
  const Eigen::Matrix4d T = A * lu.inverse();
  const Mat3 R = nearest_rotation(T.topLeftCorner<3, 3>());
  const Vec3 cA = (p_A[0] + p_A[1] + p_A[2]) / 3.0, cB = (p_B[0] + p_B[1] + p_B[2]) / 3.0;
  X = Transform::Identity();
  X.linear() = R;
  X.translation() = cA - R * cB;
  return X.matrix().allFinite();
}

}  // namespace

PoseFit absolute_orientation(const std::vector<Vec3>& p_A, const std::vector<Vec3>& p_B,
                             const AbsoluteOrientationOptions& opt) {
  PoseFit fit;
  if (p_A.size() != p_B.size()) {
    fit.message = "point sets differ in size: " + std::to_string(p_A.size()) + " vs " + std::to_string(p_B.size());
    return fit;
  }
  if (p_A.size() < 3) {
    fit.status = FitStatus::TooFewPoints;
    fit.message = "need at least 3 point pairs, got " + std::to_string(p_A.size());
    return fit;
  }
  if (!all_finite(p_A) || !all_finite(p_B)) {
    fit.message = "a point is not finite";
    return fit;
  }
  const std::size_t n_check = opt.method == AbsoluteOrientationMethod::ThreePoint ? 3 : p_A.size();
  const std::vector<Vec3> a(p_A.begin(), p_A.begin() + static_cast<long>(n_check));
  const std::vector<Vec3> b(p_B.begin(), p_B.begin() + static_cast<long>(n_check));
  const double spread = std::min(second_spread(a), second_spread(b));
  if (!(spread >= opt.min_spread)) {
    fit.status = FitStatus::Degenerate;
    fit.message = "points are collinear or coincident (second principal spread " + std::to_string(spread) +
                  " m < " + std::to_string(opt.min_spread) + " m)";
    return fit;
  }
  if (opt.method == AbsoluteOrientationMethod::ThreePoint) {
    if (!three_point(p_A, p_B, fit.X)) {
      fit.status = FitStatus::Degenerate;
      fit.message = "three-point system is singular (points collinear or coincident)";
      return fit;
    }
  } else {
    const Vec3 cA = centroid(p_A), cB = centroid(p_B);
    const Mat3 S = cross_covariance(p_A, cA, p_B, cB);
    double bound = 0;  // lambda_max <= (sum |a - cA|^2 + sum |b - cB|^2) / 2
    for (std::size_t i = 0; i < p_A.size(); ++i) bound += (p_A[i] - cA).squaredNorm() + (p_B[i] - cB).squaredNorm();
    const Mat3 R = opt.method == AbsoluteOrientationMethod::Horn ? horn_rotation(S, 0.5 * bound) : svd_rotation(S);
    fit.X = Transform::Identity();
    fit.X.linear() = R;
    fit.X.translation() = cA - R * cB;
  }
  double ss = 0;
  for (std::size_t i = 0; i < p_A.size(); ++i) ss += (p_A[i] - fit.X * p_B[i]).squaredNorm();
  fit.rms = std::sqrt(ss / static_cast<double>(p_A.size()));
  fit.status = FitStatus::Ok;
  return fit;
}

}  // namespace vgrip
