#include "vgrip/calib/synth.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>

#include "vgrip/calib/station_plan.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/geometry/units.hpp"

namespace vgrip {

namespace {

PinholeCamera chapter_camera(double fx, double fy, double cx, double cy, const Distortion& d) {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.intr = {fx, fy, 0.0, cx, cy};
  c.dist = d;
  return c;
}
}  // namespace

namespace {

// The cell: the chapter's cameras, the board flat on the table 1.2 m in front of the robot, camera 1
// about 120 mm off the flange (eye-to-hand: on a stand above the table, the board 90 mm off the flange).
SynthDataset synth_cell(const SynthOptions& opt) {
  SynthDataset s;
  CalibDataset& d = s.data;
  d.target = {8, 6, 0.012};
  d.cameras["C1"] = chapter_camera(2160, 2158, 321.3, 242.1, {-0.21, 0.15, 1e-3, -5e-4, 0.02});
  s.X_RT = make_transform(rotation_from_euler_zyx({0.3, 0.0, M_PI}), Vec3(1.2, -0.05, 0.02));  // z into the table
  s.X_FC1 = make_transform(rotation_from_euler_zyx({M_PI / 2 + 0.05, 0.04, -0.03}), Vec3(0.058, -0.112, 0.064));
  if (opt.baseline > 0) {
    d.cameras["C2"] = chapter_camera(2163, 2161, 318.7, 239.4, {-0.19, 0.11, -8e-4, 3e-4, 0.0});
    const double yaw = -std::atan2(opt.baseline, opt.distance);  // converged on the board at `distance`
    s.X_FC2 = s.X_FC1 * make_transform(rotation_from_euler_zyx({0.002, yaw, -0.003}), Vec3(opt.baseline, 0.004, 0.01));
  } else {
    s.X_FC2 = s.X_FC1;
  }
  s.eye_to_hand = opt.eye_to_hand;
  s.X_RC1 = make_transform(rotation_from_euler_zyx({0.4, 0.0, M_PI}), Vec3(1.1, 0.2, 1.3));
  s.X_RC2 = s.X_RC1 * (s.X_FC1.inverse() * s.X_FC2);
  s.X_FT = make_transform(rotation_from_euler_zyx({0.2, 0.0, M_PI}), Vec3(-0.03, 0.02, 0.09));
  return s;
}

// The board's corners in each camera at flange pose X_RF, with pixel noise; a camera that does not see
// every corner is left out. False when camera 1 (or, in a stereo rig, camera 2) misses the board.
bool observe(const SynthDataset& s, const Transform& X_RF, const SynthOptions& opt, std::mt19937& rng,
             std::normal_distribution<double>& pxn, CalibStation& st) {
  const std::vector<Vec3> corners = s.data.target.corners();
  bool c1_ok = true;
  for (const auto& [name, cam] : s.data.cameras) {
    const Transform X_CT = opt.eye_to_hand ? s.hand(name).inverse() * X_RF * s.X_FT : (X_RF * s.hand(name)).inverse() * s.X_RT;
    std::vector<Vec2> px;
    bool all = true;
    for (const Vec3& p : corners) {
      const auto u = cam.project(X_CT * p);
      if (!u || !cam.in_image(*u, 2.0)) {
        all = false;
        break;
      }
      px.push_back(*u + (opt.noise_px > 0 ? Vec2(pxn(rng), pxn(rng)) : Vec2::Zero()));
    }
    if (all) st.pixels[name] = px;
    if (name == "C1") c1_ok = all;
  }
  return c1_ok && !(opt.baseline > 0 && !st.pixels.count("C2"));
}

}  // namespace

SynthDataset make_synth_dataset(const SynthOptions& opt) {
  if (opt.poses < 1) throw std::invalid_argument("synth: poses must be >= 1");
  std::mt19937 rng(opt.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> pxn(0.0, opt.noise_px > 0 ? opt.noise_px : 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  SynthDataset s = synth_cell(opt);
  CalibDataset& d = s.data;
  std::vector<Transform> planned;  // X_RF
  if (opt.planned) {
    StationPlanOptions po;
    po.stations = opt.poses;
    po.distance = opt.distance;
    po.max_tilt_deg = opt.max_tilt_deg;
    po.max_roll_deg = opt.max_roll_deg;
    std::map<std::string, Transform> hand;
    for (const auto& [name, cam] : d.cameras) hand[name] = s.hand(name);
    planned = plan_stations(d.target, d.cameras, hand, s.target(), opt.eye_to_hand, po);
  }
  int attempts = 0;
  while (static_cast<int>(d.stations.size()) < opt.poses) {
    if (++attempts > 100000) throw std::runtime_error("synth: cannot place stations that see the board");
    Transform X_RF;
    if (opt.planned) {
      X_RF = planned[d.stations.size()];
    } else {
      const double tilt = opt.max_tilt_deg * kDeg * std::sqrt(std::abs(uni(rng)));
      const double az = M_PI * uni(rng);
      const double roll = opt.max_roll_deg * kDeg * uni(rng);
      const Transform X_C1T = board_view(d.target, tilt, az, roll, opt.distance * (1.0 + 0.08 * uni(rng)));
      // Eye-in-hand: the flange carries camera 1 to that view of the board. Eye-to-hand: the same view,
      // made by the flange carrying the board in front of the fixed camera.
      X_RF = opt.eye_to_hand ? s.X_RC1 * X_C1T * s.X_FT.inverse() : s.X_RT * X_C1T.inverse() * s.X_FC1.inverse();
    }
    CalibStation st;
    if (!observe(s, X_RF, opt, rng, pxn, st)) continue;
    s.X_RF_true.push_back(X_RF);
    Transform noisy = X_RF;
    if (opt.robot_noise_mm > 0 || opt.robot_noise_deg > 0) {
      const Vec3 dt = opt.robot_noise_mm * 1e-3 * Vec3(gauss(rng), gauss(rng), gauss(rng));
      const Vec3 dr = opt.robot_noise_deg * kDeg * Vec3(gauss(rng), gauss(rng), gauss(rng));
      noisy.linear() = X_RF.linear() * rotation_exp(dr);
      noisy.translation() += dt;
    }
    st.X_RF = noisy;
    d.stations.push_back(st);
  }
  return s;
}

const Transform& SynthDataset::hand(const std::string& camera) const {
  if (camera == "C1") return eye_to_hand ? X_RC1 : X_FC1;
  if (camera == "C2") return eye_to_hand ? X_RC2 : X_FC2;
  throw std::invalid_argument("synth: no camera " + camera);
}

void save_ground_truth(const SynthDataset& s, const std::string& path) {
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << YAML::BeginMap;
  const std::string hand = s.eye_to_hand ? "X_R" : "X_F";
  for (const auto& [name, cam] : s.data.cameras) out << YAML::Key << hand + name << YAML::Value << YAML::Flow << row_major(s.hand(name));
  out << YAML::Key << (s.eye_to_hand ? "X_FT" : "X_RT") << YAML::Value << YAML::Flow << row_major(s.target());
  if (s.data.cameras.count("C1") && s.data.cameras.count("C2"))  // the pair, as stereo.yaml holds it
    out << YAML::Key << "X_C1C2" << YAML::Value << YAML::Flow << row_major(s.hand("C1").inverse() * s.hand("C2"));
  out << YAML::EndMap;
  std::ofstream f(path);
  if (!f) throw std::runtime_error("ground truth " + path + ": cannot write");
  f << out.c_str() << "\n";
}

SynthViews make_synth_views(const PinholeCamera& cam, const ChessboardTarget& b, const SynthViewsOptions& opt) {
  std::mt19937 rng(opt.seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, opt.noise_px > 0 ? opt.noise_px : 1.0);
  const double noise = opt.noise_px > 0 ? 1.0 : 0.0;
  const Vec3 centre(0.5 * (b.cols - 1) * b.square, 0.5 * (b.rows - 1) * b.square, 0);
  const std::vector<Vec3> corners = b.corners();
  SynthViews out;
  for (int tries = 0; static_cast<int>(out.pixels.size()) < opt.views; ++tries) {
    if (tries > 1000 * opt.views) throw std::invalid_argument("make_synth_views: the board does not fit the image at that distance");
    const double tilt = opt.max_tilt_deg * M_PI / 180;
    const Mat3 R = rotation_exp(Vec3(tilt * u(rng), tilt * u(rng), 20 * M_PI / 180 * u(rng)));
    const double z = opt.distance * (1 + 0.2 * u(rng));
    // The centre's pixel anywhere in the middle 60 % of the image.
    const double x = 0.3 * u(rng) * cam.width / cam.intr.fx, y = 0.3 * u(rng) * cam.height / cam.intr.fy;
    const Transform X = make_transform(R, Vec3(x * z, y * z, z) - R * centre);
    std::vector<Vec2> px;
    for (const Vec3& p : corners) {
      const auto q = cam.project(X * p);
      if (!q || q->x() < 5 || q->y() < 5 || q->x() > cam.width - 5 || q->y() > cam.height - 5) break;
      px.push_back(*q + noise * Vec2(g(rng), g(rng)));
    }
    if (px.size() != corners.size()) continue;
    out.pixels.push_back(std::move(px));
    out.X_CT.push_back(X);
  }
  return out;
}

}  // namespace vgrip
