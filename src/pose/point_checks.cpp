#include "vgrip/pose/point_checks.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace vgrip {

bool all_finite(const std::vector<Vec3>& pts) {
  for (const Vec3& p : pts)
    if (!p.allFinite()) return false;
  return true;
}

Vec3 centroid(const std::vector<Vec3>& pts) {
  Vec3 c = Vec3::Zero();
  for (const Vec3& p : pts) c += p;
  return pts.empty() ? c : Vec3(c / static_cast<double>(pts.size()));
}

double second_spread(const std::vector<Vec3>& pts) {
  if (pts.size() < 2) return 0;
  const Vec3 c = centroid(pts);
  Mat3 C = Mat3::Zero();
  for (const Vec3& p : pts) C.noalias() += (p - c) * (p - c).transpose();
  C /= static_cast<double>(pts.size());
  // The closed-form 3x3 solver is fast but loses small eigenvalues to rounding (about 1e-8 of the
  // largest): when it reports a small spread, the iterative solver decides.
  Eigen::SelfAdjointEigenSolver<Mat3> es;
  es.computeDirect(C, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = es.eigenvalues();  // ascending: ev[1] is the middle one
  if (ev[1] > 1e-6 * ev[2]) return std::sqrt(ev[1]);
  es.compute(C, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, es.eigenvalues()[1]));
}

}  // namespace vgrip
