#include "vgrip/geometry/transform.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace vgrip {

namespace {
std::string describe(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  std::ostringstream os;
  os.precision(17);
  os << "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) os << (r || c ? " " : "") << m(r, c);
    if (r + 1 < m.rows()) os << ";";
  }
  os << "]";
  return os.str();
}
}  // namespace

bool is_rotation(const Mat3& R, double tol) {
  if (!R.allFinite()) return false;
  const double ortho = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  return ortho <= tol && std::abs(R.determinant() - 1.0) <= tol;
}

void require_finite(const Eigen::Ref<const Eigen::MatrixXd>& m, const char* what) {
  if (!m.allFinite()) throw std::invalid_argument(std::string(what) + " is not finite: " + describe(m));
}

void require_rotation(const Mat3& R, const char* what, double tol) {
  require_finite(R, what);
  if (!is_rotation(R, tol)) {
    const double ortho = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
    std::ostringstream os;
    os << what << " is not a rotation (max |R^T R - I| = " << ortho << ", det = " << R.determinant()
       << ", tolerance " << tol << "): " << describe(R);
    throw std::invalid_argument(os.str());
  }
}

Transform make_transform(const Mat3& R, const Vec3& p, const char* what) {
  require_rotation(R, what);
  require_finite(p, "translation");
  Transform X = Transform::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

Transform transform_from_row_major(const double* m16, const char* what) {
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> M(m16);
  require_finite(M, what);
  if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12)
    throw std::invalid_argument(std::string(what) + ": last row must be 0 0 0 1, got " + describe(M.row(3)));
  return make_transform(M.topLeftCorner<3, 3>(), M.topRightCorner<3, 1>(), what);
}

void transform_to_row_major(const Transform& X, double* m16) {
  Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> M(m16);
  M = X.matrix();
}

Mat3 nearest_rotation(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

double rotation_distance(const Mat3& R1, const Mat3& R2) {
  const Mat3 D = R1.transpose() * R2;
  // atan2 form: accurate at small and large angles alike.
  const Vec3 s(D(2, 1) - D(1, 2), D(0, 2) - D(2, 0), D(1, 0) - D(0, 1));
  return std::atan2(0.5 * s.norm(), 0.5 * (D.trace() - 1.0));
}

Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace vgrip
