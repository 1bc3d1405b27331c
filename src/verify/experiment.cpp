#include "vgrip/verify/experiment.hpp"

#include "experiment_detail.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>

#include "vgrip/calib/refine.hpp"
#include "vgrip/calib/rig_calibration.hpp"
#include "vgrip/calib/synth.hpp"
#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/pose/multiview.hpp"
#include "vgrip/stereo/triangulator.hpp"
#include "vgrip/vision/part_model.hpp"
#include "vgrip/vision/render.hpp"
#include "vgrip/vision/tag_detector.hpp"
#include "vgrip/geometry/units.hpp"

namespace vgrip {

using namespace verify_detail;

namespace {

Transform from_params(const Eigen::Matrix<double, 6, 1>& p) {
  return make_transform(rotation_from_euler_zyx({p[3], p[4], p[5]}), p.head<3>());
}

double stdev(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  double m = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

double mean(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m += x;
  return v.empty() ? 0 : m / static_cast<double>(v.size());
}


}  // namespace

std::array<Vec3, 3> experiment_features_O(double size) {
  // A triangle `size` long and 2/3 of it wide around O's origin (the features' centroid), the first two along x.
  const double k = size / 0.12;
  return {k * Vec3(-0.05, -0.08 / 3, 0), k * Vec3(0.07, -0.08 / 3, 0), k * Vec3(-0.02, 0.16 / 3, 0)};
}

double Iso9283::rp_deg_max() const { return std::max({rp_deg[0], rp_deg[1], rp_deg[2]}); }
double Iso9283::ap_deg_max() const { return std::max({ap_deg[0], ap_deg[1], ap_deg[2]}); }

Iso9283 iso9283(const std::vector<PoseKuka>& measured, const PoseKuka& truth) {
  Iso9283 r;
  if (measured.empty()) return r;
  const double n = static_cast<double>(measured.size());
  Vec3 bary = Vec3::Zero();
  for (const PoseKuka& p : measured) bary += Vec3(p.v[0], p.v[1], p.v[2]) / n;
  std::vector<double> l;
  for (const PoseKuka& p : measured) l.push_back((Vec3(p.v[0], p.v[1], p.v[2]) - bary).norm());
  r.rp_mm = mean(l) + 3 * stdev(l);
  r.ap_mm = (bary - Vec3(truth.v[0], truth.v[1], truth.v[2])).norm();
  for (int a = 0; a < 3; ++a) {
    std::vector<double> ang;  // unwrapped about the first measurement
    for (const PoseKuka& p : measured) ang.push_back(measured[0].v[3 + a] + angle_diff_deg(p.v[3 + a], measured[0].v[3 + a]));
    r.rp_deg[a] = 3 * stdev(ang);
    r.ap_deg[a] = std::abs(angle_diff_deg(mean(ang), truth.v[3 + a]));
  }
  return r;
}

ObjectPose object_pose_from_points(const std::array<Vec3, 3>& P, const std::array<Vec3, 3>& m) {
  ObjectPose out;
  const Vec3 e1 = P[1] - P[0], e2 = P[2] - P[0];
  const Vec3 z = e1.cross(e2);
  if (!P[0].allFinite() || !P[1].allFinite() || !P[2].allFinite()) {
    out.message = "a point is not finite";
    return out;
  }
  if (e1.norm() < 1e-9 || z.norm() < 1e-12) {
    out.status = FitStatus::Degenerate;
    out.message = "the 3 points are collinear or coincident";
    return out;
  }
  Mat3 R;
  R.col(0) = e1.normalized();
  R.col(2) = z.normalized();
  R.col(1) = R.col(2).cross(R.col(0));
  const Transform X0 = make_transform(R, (P[0] + P[1] + P[2]) / 3.0 - R * ((m[0] + m[1] + m[2]) / 3.0));
  out.eq16 = to_pose(X0);
  // NLSF: Gauss-Newton on (x, y, z, A, B, C), numeric Jacobian, from the eq. (16) frame.
  const EulerZYX e0 = euler_zyx_from_rotation(R).solutions[0];
  Eigen::Matrix<double, 6, 1> p;
  p << X0.translation(), e0.A, e0.B, e0.C;
  const auto residual = [&](const Eigen::Matrix<double, 6, 1>& q) {
    const Transform X = from_params(q);
    Eigen::Matrix<double, 9, 1> r;
    for (int i = 0; i < 3; ++i) r.segment<3>(3 * i) = X * m[i] - P[i];
    return r;
  };
  for (int it = 0; it < 20; ++it) {
    const Eigen::Matrix<double, 9, 1> r0 = residual(p);
    Eigen::Matrix<double, 9, 6> J;
    for (int j = 0; j < 6; ++j) {
      Eigen::Matrix<double, 6, 1> q = p;
      q[j] += 1e-7;
      J.col(j) = (residual(q) - r0) / 1e-7;
    }
    const Eigen::Matrix<double, 6, 1> step = (J.transpose() * J).ldlt().solve(-J.transpose() * r0);
    p += step;
    if (step.norm() < 1e-12) break;
  }
  out.nlsf = to_pose(from_params(p));
  out.status = p.allFinite() ? FitStatus::Ok : FitStatus::NoConvergence;
  if (!out.ok()) out.message = "NLSF diverged";
  return out;
}

const char* to_string(Variant v) {
  switch (v) {
    case Variant::DistortionCorrected: return "distortion, GA corrections";
    case Variant::NoDistortionCorrected: return "no distortion, GA corrections";
    case Variant::DistortionUncorrected: return "distortion, no corrections";
    case Variant::Vgrip: return "vgrip (lsq, stereo pose fit)";
    case Variant::TrueChapter: return "true calibration, chapter's way";
    case Variant::TrueVgrip: return "true calibration, vgrip's way";
  }
  return "?";
}

}  // namespace vgrip
