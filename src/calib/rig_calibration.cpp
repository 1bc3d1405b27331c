#include "vgrip/calib/rig_calibration.hpp"

#include <algorithm>
#include <cmath>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/pose/pnp.hpp"
#include "vgrip/stereo/triangulator.hpp"

namespace vgrip {

Transform robot_chain(const Transform& X_RF, bool eye_to_hand) { return eye_to_hand ? X_RF.inverse() : X_RF; }

std::vector<std::optional<Transform>> target_poses(const CalibDataset& d, const std::string& camera) {
  const PinholeCamera& cam = d.cameras.at(camera);
  const std::vector<Vec3> corners = d.target.corners();
  std::vector<std::optional<Transform>> out;
  for (const CalibStation& s : d.stations) {
    const auto it = s.pixels.find(camera);
    if (it == s.pixels.end()) {
      out.push_back(std::nullopt);
      continue;
    }
    PnpOptions o;
    o.seed = PnpSeed::Ippe;
    const PnpResult r = solve_pnp(cam, corners, it->second, o);
    out.push_back(r.fit.ok() ? std::optional<Transform>(r.fit.X) : std::nullopt);
  }
  return out;
}

int align_board_turns(CalibDataset& d, const std::vector<std::set<std::string>>& turnable) {
  const ChessboardTarget& t = d.target;
  if ((t.cols + t.rows) % 2 == 1 || turnable.size() != d.stations.size() ||
      std::all_of(turnable.begin(), turnable.end(), [](const std::set<std::string>& s) { return s.empty(); }))
    return 0;
  const Mat3 Rz_pi = Vec3(-1, -1, 1).asDiagonal();
  // The board turned about its centre: corner i becomes corner n - 1 - i.
  const Transform F = make_transform(Rz_pi, Vec3((t.cols - 1) * t.square, (t.rows - 1) * t.square, 0));
  std::map<std::string, std::vector<std::optional<Transform>>> X_CT;
  std::map<std::string, std::vector<bool>> aligned;
  int turned = 0;
  for (const auto& [cam, c] : d.cameras) {
    X_CT[cam] = target_poses(d, cam);
    std::vector<bool>& done = aligned[cam];
    done.assign(d.stations.size(), false);
    for (std::size_t k = 0; k < d.stations.size(); ++k)
      if (X_CT[cam][k] && !turnable[k].count(cam)) done[k] = true;  // given pixels keep their order
    for (std::size_t k = 0; k < d.stations.size(); ++k) {
      std::optional<Transform>& X = X_CT[cam][k];
      if (!X || done[k]) continue;
      const Mat3 R0 = X->linear(), R1 = R0 * Rz_pi;
      double e0 = 0, e1 = 0;
      bool judged = false;
      for (const auto& [other, poses] : X_CT) {  // cameras aligned before this one, at this station
        if (other == cam || !aligned.count(other) || !aligned.at(other)[k] || !poses[k]) continue;
        e0 += rotation_distance(poses[k]->linear(), R0);
        e1 += rotation_distance(poses[k]->linear(), R1);
        judged = true;
      }
      if (!judged)
        for (std::size_t r = 0; r < d.stations.size(); ++r) {  // this camera's aligned views
          if (!done[r]) continue;
          const double robot = rotation_distance(d.stations[r].X_RF.linear(), d.stations[k].X_RF.linear());
          e0 += std::abs(rotation_distance(X_CT[cam][r]->linear(), R0) - robot);
          e1 += std::abs(rotation_distance(X_CT[cam][r]->linear(), R1) - robot);
        }
      if (e1 < e0) {
        *X = *X * F;
        std::vector<Vec2>& px = d.stations[k].pixels.at(cam);
        std::reverse(px.begin(), px.end());
        ++turned;
      }
      done[k] = true;
    }
  }
  return turned;
}

std::string check_dataset(const CalibDataset& d) {
  if (d.stations.size() < 3) return "need at least 3 stations, got " + std::to_string(d.stations.size());
  for (const auto& [name, cam] : d.cameras) {
    int views = 0;
    for (const CalibStation& s : d.stations) views += s.pixels.count(name) ? 1 : 0;
    if (views < 3) return "camera " + name + " saw the target at " + std::to_string(views) + " stations (need 3)";
  }
  // A robot that never moved (the same pose recorded at every station) says so, and which stations.
  std::vector<std::size_t> moved;
  for (std::size_t k = 1; k < d.stations.size(); ++k) {
    const Transform D = d.stations[0].X_RF.inverse() * d.stations[k].X_RF;
    if (D.translation().norm() > 1e-4 || rotation_distance(D.linear(), Mat3::Identity()) > 1e-4) moved.push_back(k);
  }
  if (moved.empty())
    return "all " + std::to_string(d.stations.size()) +
           " stations record the same robot pose (within 0.1 mm and 0.006 deg of station 1's): the robot poses were not "
           "recorded, or the robot did not move between the images";
  std::vector<Transform> X_RF;
  for (const CalibStation& s : d.stations) X_RF.push_back(s.X_RF);
  const StationDiversity div = station_diversity(X_RF, 0.5);
  if (!div.adequate) return "station motions do not rotate about two non-parallel axes: " + div.advice;
  return "";
}

namespace {
Transform chordal_mean(const std::vector<Transform>& Xs) {
  Mat3 R = Mat3::Zero();
  Vec3 t = Vec3::Zero();
  for (const Transform& X : Xs) {
    R += X.linear();
    t += X.translation();
  }
  Transform M = Transform::Identity();
  M.linear() = nearest_rotation(R);
  M.translation() = t / static_cast<double>(Xs.size());
  return M;
}
}  // namespace

namespace {
Transform estimate_target(const CalibDataset& d, const RigCalibration& c, const StationPoses& poses) {
  std::vector<Transform> targets;
  for (const auto& [name, X_hand] : c.X_hand) {
    const auto& X_CT = poses.X_CT.at(name);
    for (std::size_t k = 0; k < X_CT.size(); ++k)
      if (X_CT[k]) targets.push_back(robot_chain(d.stations[k].X_RF, c.eye_to_hand) * X_hand * *X_CT[k]);
  }
  return targets.empty() ? c.X_target : chordal_mean(targets);
}
}  // namespace

ClosedFormRig calibrate_closed_form(const CalibDataset& d, HandEyeMethod method, bool eye_to_hand, TargetPoses mode) {
  ClosedFormRig out;
  out.message = check_dataset(d);
  if (!out.message.empty()) {
    out.status = CalibStatus::InsufficientData;
    return out;
  }
  out.calib.eye_to_hand = eye_to_hand;
  out.calib.method = to_string(method);
  const StationPoses poses = station_target_poses(d, mode);
  for (const auto& [name, X_CT] : poses.X_CT) {
    std::vector<HandEyeStation> st;
    for (std::size_t k = 0; k < X_CT.size(); ++k)
      if (X_CT[k]) st.push_back({d.stations[k].X_RF, *X_CT[k]});
    HandEyeOptions o;
    o.eye_to_hand = eye_to_hand;
    const HandEyeResult r = solve_hand_eye(st, method, o);
    out.per_camera[name] = r;
    if (!r.ok()) {
      out.status = r.status;
      out.message = "camera " + name + ": " + r.message;
      return out;
    }
    out.calib.X_hand[name] = r.X;
  }
  out.calib.X_target = estimate_target(d, out.calib, poses);
  out.status = CalibStatus::Ok;
  return out;
}

Transform estimate_target(const CalibDataset& d, const RigCalibration& c) {
  return estimate_target(d, c, station_target_poses(d, TargetPoses::Mono));
}

double reprojection_rms(const CalibDataset& d, const RigCalibration& c, const std::string& camera) {
  const PinholeCamera& cam = d.cameras.at(camera);
  const std::vector<Vec3> corners = d.target.corners();
  double ss = 0;
  int n = 0;
  for (const CalibStation& s : d.stations) {
    const auto it = s.pixels.find(camera);
    if (it == s.pixels.end()) continue;
    const Transform X_CT = (robot_chain(s.X_RF, c.eye_to_hand) * c.X_hand.at(camera)).inverse() * c.X_target;
    for (std::size_t i = 0; i < corners.size(); ++i) {
      const auto u = cam.project(X_CT * corners[i]);
      ss += u ? (*u - it->second[i]).squaredNorm() : 1e6;
      ++n;
    }
  }
  return n ? std::sqrt(ss / n) : 0.0;
}

std::optional<Repeatability> stereo_repeatability(const CalibDataset& d, const RigCalibration& c) {
  if (!d.cameras.count("C1") || !d.cameras.count("C2") || !c.X_hand.count("C1") || !c.X_hand.count("C2"))
    return std::nullopt;
  StereoRig rig{d.cameras.at("C1"), d.cameras.at("C2"), c.X_hand.at("C1").inverse() * c.X_hand.at("C2")};
  const StereoTriangulator tri(rig);
  const std::size_t n = static_cast<std::size_t>(d.target.cols * d.target.rows);
  std::vector<std::vector<Vec3>> pts(n);  // per corner, per station, in the cell frame
  Repeatability rep;
  for (const CalibStation& s : d.stations) {
    if (!s.pixels.count("C1") || !s.pixels.count("C2")) continue;
    // The frame the target is fixed in: the robot base (eye-in-hand) or the flange (eye-to-hand).
    const Transform X = robot_chain(s.X_RF, c.eye_to_hand) * c.X_hand.at("C1");
    std::vector<Vec3> here;
    for (std::size_t i = 0; i < n; ++i) {
      const Triangulation t = tri.from_pixels(s.pixels.at("C1")[i], s.pixels.at("C2")[i]);
      if (!t.ok()) break;
      here.push_back(X * t.p_C1);
    }
    if (here.size() != n) continue;
    for (std::size_t i = 0; i < n; ++i) pts[i].push_back(here[i]);
    ++rep.stations;
  }
  if (rep.stations < 2) return std::nullopt;
  rep.points = static_cast<int>(n);
  double ss = 0;
  int cnt = 0;
  for (const auto& p : pts) {
    Vec3 mean = Vec3::Zero();
    for (const Vec3& q : p) mean += q;
    mean /= static_cast<double>(p.size());
    for (const Vec3& q : p) {
      const double e = (q - mean).norm();
      ss += e * e;
      ++cnt;
      rep.max_mm = std::max(rep.max_mm, e * 1e3);
      rep.max_vs_first_mm = std::max(rep.max_vs_first_mm, (q - p[0]).cwiseAbs().maxCoeff() * 1e3);
    }
  }
  rep.rms_mm = std::sqrt(ss / cnt) * 1e3;
  return rep;
}

TargetScatter target_scatter(const CalibDataset& d, const RigCalibration& c, const std::string& camera) {
  const auto poses = target_poses(d, camera);
  std::vector<Transform> t;
  for (std::size_t k = 0; k < poses.size(); ++k)
    if (poses[k]) t.push_back(robot_chain(d.stations[k].X_RF, c.eye_to_hand) * c.X_hand.at(camera) * *poses[k]);
  TargetScatter s;
  if (t.empty()) return s;
  const Transform m = chordal_mean(t);
  for (const Transform& X : t) {
    s.rms_mm += (X.translation() - m.translation()).squaredNorm();
    s.rms_deg += std::pow(rotation_distance(X.linear(), m.linear()), 2);
  }
  s.rms_mm = std::sqrt(s.rms_mm / t.size()) * 1e3;
  s.rms_deg = std::sqrt(s.rms_deg / t.size()) * 180.0 / M_PI;
  return s;
}

}  // namespace vgrip
