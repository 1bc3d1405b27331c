#include <ceres/ceres.h>

#include "ceres_pose.hpp"
#include "vgrip/calib/rig_calibration.hpp"

namespace vgrip {

namespace {

using calib_detail::from_params;
using calib_detail::to_params;

// p_C1 = X_C1T p_T (camera 1), p_C2 = X_C1C2^-1 X_C1T p_T (camera 2).
struct PairCornerCost {
  Intrinsics K;
  Distortion D;
  Vec3 p_T;
  Vec2 uv;
  template <typename T>
  bool operator()(const T* X_C1T, const T* X_C1C2, T* res) const {
    T pt[3] = {T(p_T.x()), T(p_T.y()), T(p_T.z())}, p[3];
    ceres::AngleAxisRotatePoint(X_C1T, pt, p);
    for (int i = 0; i < 3; ++i) p[i] += X_C1T[3 + i];
    if (!X_C1C2) return calib_detail::reprojection_residual(K, D, p, uv, res);
    T q[3];
    calib_detail::inverse_transform_point(X_C1C2, p, q);
    return calib_detail::reprojection_residual(K, D, q, uv, res);
  }
};

// Camera 1's corners carry only the station's pose: the pair's cost without X_C1C2.
struct C1Cost {
  PairCornerCost c;
  template <typename T>
  bool operator()(const T* X_C1T, T* res) const {
    return c(X_C1T, static_cast<const T*>(nullptr), res);
  }
};

}  // namespace

StationPoses station_target_poses(const CalibDataset& d, TargetPoses mode) {
  StationPoses out;
  for (const auto& [name, cam] : d.cameras) out.X_CT[name] = target_poses(d, name);
  if (mode == TargetPoses::Mono || !out.X_CT.count("C1") || !out.X_CT.count("C2")) return out;
  std::vector<std::optional<Transform>>& p1 = out.X_CT["C1"];
  std::vector<std::optional<Transform>>& p2 = out.X_CT["C2"];
  // The pair's X_C1C2 from the stations both cameras saw (chordal mean), then one bundle over every corner.
  Mat3 Rs = Mat3::Zero();
  Vec3 ts = Vec3::Zero();
  int both = 0;
  for (std::size_t k = 0; k < d.stations.size(); ++k)
    if (p1[k] && p2[k]) {
      const Transform X = *p1[k] * p2[k]->inverse();
      Rs += X.linear();
      ts += X.translation();
      ++both;
    }
  if (both < 3) return out;
  std::array<double, 6> rig;
  to_params(make_transform(nearest_rotation(Rs), ts / both), rig.data());
  std::vector<std::array<double, 6>> pose(d.stations.size());
  std::vector<bool> seen(d.stations.size(), false);
  const std::vector<Vec3> corners = d.target.corners();
  ceres::Problem problem;
  for (std::size_t k = 0; k < d.stations.size(); ++k) {
    if (!p1[k] && !p2[k]) continue;
    const Transform X_C1C2 = from_params(rig.data());
    to_params(p1[k] ? *p1[k] : X_C1C2 * *p2[k], pose[k].data());
    seen[k] = true;
    for (const auto& [name, px] : d.stations[k].pixels) {
      if (name != "C1" && name != "C2") continue;
      if ((name == "C1" && !p1[k]) || (name == "C2" && !p2[k])) continue;  // a view its own PnP refused
      const PinholeCamera& cam = d.cameras.at(name);
      for (std::size_t i = 0; i < corners.size(); ++i) {
        const PairCornerCost c{cam.intr, cam.dist, corners[i], px[i]};
        if (name == "C1")
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<C1Cost, 2, 6>(new C1Cost{c}), new ceres::HuberLoss(1.0),
                                   pose[k].data());
        else
          problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PairCornerCost, 2, 6, 6>(new PairCornerCost(c)),
                                   new ceres::HuberLoss(1.0), pose[k].data(), rig.data());
      }
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_SCHUR;
  so.max_num_iterations = 50;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) return out;
  const Transform X_C1C2 = from_params(rig.data());
  if (!X_C1C2.matrix().allFinite()) return out;
  for (std::size_t k = 0; k < d.stations.size(); ++k) {
    if (!seen[k]) continue;
    const Transform X_C1T = from_params(pose[k].data());
    if (!X_C1T.matrix().allFinite()) return out;
    // Each camera keeps the stations it saw: a pose for a view that is not there would be no measurement.
    if (p1[k]) p1[k] = X_C1T;
    if (p2[k]) p2[k] = X_C1C2.inverse() * X_C1T;
  }
  out.X_C1C2 = X_C1C2;
  return out;
}

}  // namespace vgrip
