// run_experiment (section 5) as a list of steps: the object, then per baseline the rig's calibration,
// the object positions and vantage points, the chapter's GA, the variants' calibrations and the
// measurements with their repeatability and ISO 9283 figures. One random stream runs through the steps
// in this order, so a seed gives one experiment.
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>

#include "experiment_detail.hpp"
#include "vgrip/calib/refine.hpp"
#include "vgrip/calib/rig_calibration.hpp"
#include "vgrip/calib/synth.hpp"
#include "vgrip/pose/multiview.hpp"
#include "vgrip/stereo/triangulator.hpp"
#include "vgrip/verify/experiment.hpp"
#include "vgrip/vision/part_model.hpp"
#include "vgrip/vision/render.hpp"
#include "vgrip/vision/tag_detector.hpp"

namespace vgrip {

using namespace verify_detail;

namespace {

/// Camera 1 at a vantage point: yaw A and pitch B (KUKA ZYX, C = 180 deg: looking down), placed so the
/// object's centre lies half way between the two cameras' optical axes at the sampled distance.
Transform vantage_camera(const Vec3& centre_R, double yaw, double pitch, double roll, double distance,
                         const Transform& X_C1C2) {
  const Mat3 R_RC1 = rotation_from_euler_zyx({yaw, pitch, M_PI + roll});
  const Vec3 t = X_C1C2.translation(), r = X_C1C2.linear().col(2);
  Vec3 aim(0, 0, distance);
  if (std::abs(r.z()) > 1e-6) aim = 0.5 * (aim + (t + (distance - t.z()) / r.z() * r));
  return make_transform(R_RC1, centre_R - R_RC1 * aim);
}


/// A vantage point: the flange, the features' pixels in both cameras, where camera 1 stood.
struct Vp {
  Transform X_RF;
  std::array<Vec2, 3> px1, px2;
  double distance_mm, yaw_deg, pitch_deg;
};

/// A variant's hand-eye frames, and whether its measurement knows the lenses' distortion and fits the
/// pose to the pixels of both cameras.
struct Calib {
  Transform X_FC1, X_FC2;
  bool distortion, stereo_fit;
};

/// One baseline's rig and its calibrations.
struct Rig {
  SynthDataset synth;
  PinholeCamera c1, c2;
  std::unique_ptr<CameraRenderer> r1, r2;
  CalibDataset cal;
  ClosedFormRig cf;
  LsqResult lsq;
};

class Experiment {
 public:
  explicit Experiment(const ExperimentOptions& opt) : opt_(opt), rng_(opt.seed), image_rng_(opt.seed + 7) {
    check_options();
    res_.options = opt;
    make_object();
  }
  ExperimentResult run() {
    for (double baseline : opt_.baselines) {
      BaselineResult br;
      br.baseline = baseline;
      char hb[96];
      std::snprintf(hb, sizeof hb, "baseline %.0f mm: ", baseline * 1e3);
      head_ = hb;
      const Rig rig = calibrate_rig(baseline, br);
      std::vector<Transform> X_RO;
      const std::vector<std::vector<Vp>> vps = place_vantage_points(rig, X_RO);
      const GaResult ga = run_ga(rig, vps[0], br);
      const std::array<Calib, kVariants> calib = variants(rig, ga);
      for (int v = 0; v < kVariants; ++v) {
        br.hand_eye_err_mm[v][0] = position_error_mm(calib[v].X_FC1, rig.synth.X_FC1);
        br.hand_eye_err_mm[v][1] = position_error_mm(calib[v].X_FC2, rig.synth.X_FC2);
        br.hand_eye_err_deg[v][0] = rotation_error_deg(calib[v].X_FC1, rig.synth.X_FC1);
        br.hand_eye_err_deg[v][1] = rotation_error_deg(calib[v].X_FC2, rig.synth.X_FC2);
      }
      const std::vector<StereoTriangulator> tri = triangulators(rig, calib);
      for (int j = 0; j < opt_.object_positions; ++j) br.ops.push_back(measure_position(calib, tri, X_RO[j], vps[j], br));
      char b[200];
      std::snprintf(b, sizeof b, "measured; RP (distortion, GA) %.2f mm %.2f deg, vgrip %.2f mm %.2f deg, true calibration %.2f mm %.2f deg",
                    br.worst_rp_mm[0], br.worst_rp_deg[0], br.worst_rp_mm[3], br.worst_rp_deg[3], br.worst_rp_mm[5], br.worst_rp_deg[5]);
      say(head_ + b);
      res_.baselines.push_back(std::move(br));
    }
    res_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    return res_;
  }

 private:
  void say(const std::string& s) const {
    if (opt_.progress) opt_.progress(s);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * u01_(rng_); }
  void check_options() const;
  void make_object();
  Rig calibrate_rig(double baseline, BaselineResult& br);
  void detect_calibration_corners(Rig& rig);
  std::vector<std::vector<Vp>> place_vantage_points(const Rig& rig, std::vector<Transform>& X_RO);
  bool tag_centres(const CameraRenderer& r, const Transform& X_RC, const Transform& X_RW, std::array<Vec2, 3>& px);
  GaResult run_ga(const Rig& rig, const std::vector<Vp>& first_position, BaselineResult& br);
  std::array<Calib, kVariants> variants(const Rig& rig, const GaResult& ga) const;
  static std::vector<StereoTriangulator> triangulators(const Rig& rig, const std::array<Calib, kVariants>& calib);
  ObjectPositionResult measure_position(const std::array<Calib, kVariants>& calib, const std::vector<StereoTriangulator>& tri,
                                        const Transform& X_RO, const std::vector<Vp>& vps, BaselineResult& br) const;
  ObjectPose measure_variant(const Calib& calib, const StereoTriangulator& tri, const Vp& vp) const;
  void summarise(ObjectPositionResult& op, BaselineResult& br) const;

  const ExperimentOptions& opt_;
  const std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  ExperimentResult res_;
  std::string head_;
  // The object: with images a box whose top face carries a small AprilTag centred on each feature (ids
  // 0, 1, 2); a feature's pixel is its tag's centre, found by the tag detector in the rendered images.
  std::array<Vec3, 3> feat_;
  double tag_size_ = 0;
  BoxPartModel part_;
  Transform X_WO_ = Transform::Identity();  ///< O on the top face
  Vec3 centre_O_ = Vec3::Zero();
  TagDetector detector_;
  std::mt19937 rng_, image_rng_;
  std::uniform_real_distribution<double> u01_{0.0, 1.0};
  std::normal_distribution<double> pxn_{0.0, 1.0};
};

void Experiment::check_options() const {
  const ExperimentOptions& o = opt_;
  if (o.baselines.empty() || !(o.feature_size >= 0.01 && o.feature_size <= 0.5) || o.object_positions < 1 || o.vantage_points < 2 ||
      o.noise_px < 0 || !(o.min_distance > 0 && o.min_distance < o.max_distance) || o.calibration_stations < 3)
    throw std::invalid_argument("verify: baselines, a feature size of 0.01 .. 0.5 m, >= 1 object position, >= 2 vantage points, >= 3 calibration "
                                "stations, 0 < min distance < max distance");
  for (double b : o.baselines)
    if (!(b >= 0.05 && b <= 1.0)) throw std::invalid_argument("verify: a baseline outside 0.05 .. 1 m");
}

void Experiment::make_object() {
  feat_ = experiment_features_O(opt_.feature_size);
  const double k = opt_.feature_size / 0.12;
  tag_size_ = 0.025 * k;
  part_ = BoxPartModel::with_tags(k * Vec3(0.18, 0.15, 0.05), 0, 0.5);
  X_WO_ = make_transform(Mat3::Identity(), Vec3(0, 0, 0.5 * part_.size.z()));
  part_.tags.clear();
  for (int i = 0; i < 3; ++i) {
    TagPlacement t;
    t.id = i;
    t.texture = apriltag_texture(TagFamily::Tag36h11, i, 10);
    t.size = tag_size_;
    t.X_WT = X_WO_ * make_transform(Vec3(1, -1, -1).asDiagonal().toDenseMatrix(), feat_[i]);  // x right, y down, z into the part
    part_.tags.push_back(t);
  }
  centre_O_ = (feat_[0] + feat_[1] + feat_[2]) / 3.0;
  res_.features_O = feat_;
}

// The rig and its calibration data (a chessboard seen from stations around 400 mm), the chapter's closed
// form and vgrip's least squares.
Rig Experiment::calibrate_rig(double baseline, BaselineResult& br) {
  SynthOptions so;
  so.poses = opt_.calibration_stations;
  so.noise_px = opt_.noise_px;
  so.robot_noise_mm = opt_.robot_noise_mm;
  so.robot_noise_deg = opt_.robot_noise_deg;
  so.baseline = baseline;
  so.distance = opt_.focus;
  so.seed = opt_.seed + static_cast<unsigned>(std::lround(baseline * 1e3));
  Rig rig;
  rig.synth = make_synth_dataset(so);
  rig.c1 = rig.synth.data.cameras.at("C1");
  rig.c2 = rig.synth.data.cameras.at("C2");
  if (opt_.images) rig.r1 = std::make_unique<CameraRenderer>(rig.c1), rig.r2 = std::make_unique<CameraRenderer>(rig.c2);
  rig.cal = rig.synth.data;
  if (opt_.images) detect_calibration_corners(rig);
  // The chapter calibrated each camera on its own: its closed form gets each camera's own PnP, not the
  // pair's bundle that `vgrip calibrate` now feeds the closed forms.
  rig.cf = calibrate_closed_form(rig.cal, opt_.method, false, TargetPoses::Mono);
  if (!rig.cf.ok()) throw std::runtime_error(head_ + "closed-form hand-eye failed: " + rig.cf.message);
  // The simulated robot's noise is known: the priors get it (none: the poses as recorded, exact).
  LsqOptions lo;
  lo.estimate_robot_noise = false;
  if (opt_.robot_noise_mm > 0 && opt_.robot_noise_deg > 0) lo.robot_sigma_mm = opt_.robot_noise_mm, lo.robot_sigma_deg = opt_.robot_noise_deg;
  rig.lsq = refine_lsq(rig.cal, rig.cf.calib, lo);
  if (!rig.lsq.ok()) throw std::runtime_error(head_ + std::string("least squares failed: ") + rig.lsq.message);
  br.lsq_rms_px = rig.lsq.final_rms_px;
  say(head_ + "closed form (" + to_string(opt_.method) + ") and least squares done");
  return rig;
}

// With images the calibration's corners too come from rendered views of the chessboard, through the
// detector (and put in one order: the 8x6 board looks the same turned 180 deg).
void Experiment::detect_calibration_corners(Rig& rig) {
  CalibDataset& cal = rig.cal;
  const auto texture = chessboard_texture(cal.target.cols, cal.target.rows, 16);
  std::vector<std::set<std::string>> detected(cal.stations.size());
  int missed = 0;
  for (std::size_t k = 0; k < cal.stations.size(); ++k)
    for (const auto& [name, r] : {std::pair{"C1", rig.r1.get()}, {"C2", rig.r2.get()}}) {
      const Transform X_CT = (rig.synth.X_RF_true[k] * rig.synth.hand(name)).inverse() * rig.synth.X_RT;
      const GrayImage img = r->render({chessboard_quad(cal.target.cols, cal.target.rows, cal.target.square, X_CT, texture)}, 128,
                                      opt_.noise_gray, image_rng_);
      const auto px = detect_chessboard(img, cal.target, &r->camera());
      if (px) {
        cal.stations[k].pixels[name] = *px;
        detected[k].insert(name);
      } else {
        cal.stations[k].pixels.erase(name);
        ++missed;
      }
    }
  align_board_turns(cal, detected);
  say(head_ + "calibration corners detected in " + std::to_string(2 * cal.stations.size() - missed) + " of " +
      std::to_string(2 * cal.stations.size()) + " rendered chessboard views");
}

// Object positions on the table (the board's place), turned and tilted a little, and the vantage points
// around each: drawn again until the features (with images: a whole tag around each) are in both views.
std::vector<std::vector<Vp>> Experiment::place_vantage_points(const Rig& rig, std::vector<Transform>& X_RO) {
  const PinholeCamera &c1 = rig.c1, &c2 = rig.c2;
  const Transform X_C1C2_true = rig.synth.X_FC1.inverse() * rig.synth.X_FC2;
  std::vector<std::vector<Vp>> vps(static_cast<std::size_t>(opt_.object_positions));
  X_RO.assign(static_cast<std::size_t>(opt_.object_positions), Transform::Identity());
  int undetected = 0;
  for (int j = 0; j < opt_.object_positions; ++j) {
    const double ang = 2 * M_PI * j / opt_.object_positions;
    X_RO[j] = make_transform(rotation_from_euler_zyx({uniform(-0.6, 0.6), uniform(-0.1, 0.1), uniform(-0.1, 0.1)}),
                             Vec3(1.2 + 0.12 * std::cos(ang), -0.05 + 0.12 * std::sin(ang), 0.02));
    const Vec3 centre_R = X_RO[j] * centre_O_;
    for (int tries = 0; static_cast<int>(vps[j].size()) < opt_.vantage_points; ++tries) {
      if (tries > 100000)
        throw std::runtime_error(head_ + "cannot place vantage points that see the object" +
                                 (opt_.images ? " with a whole tag around each feature in both views: try a smaller feature size (0.06 m fits)" : ""));
      const double yaw = uniform(opt_.min_yaw_deg, opt_.max_yaw_deg) * kDeg;
      const double pitch = uniform(opt_.min_pitch_deg, opt_.max_pitch_deg) * kDeg;
      const double d = uniform(opt_.min_distance, opt_.max_distance);
      const Transform X_RC1 = vantage_camera(centre_R, yaw, pitch, uniform(-10, 10) * kDeg, d, X_C1C2_true);
      const Transform X_RC2 = X_RC1 * X_C1C2_true;
      Vp vp;
      bool seen = true;
      // With images a whole tag, white border included, must be in both views around each feature.
      const double margin = 10 + (opt_.images ? 0.8 * tag_size_ * c1.intr.fx / std::max(0.1, d) : 0.0);
      for (int i = 0; i < 3 && seen; ++i) {
        const auto a = c1.project(X_RC1.inverse() * (X_RO[j] * feat_[i]));
        const auto b = c2.project(X_RC2.inverse() * (X_RO[j] * feat_[i]));
        seen = a && b && c1.in_image(*a, margin) && c2.in_image(*b, margin);
        if (seen) {
          vp.px1[i] = *a + opt_.noise_px * Vec2(pxn_(rng_), pxn_(rng_));
          vp.px2[i] = *b + opt_.noise_px * Vec2(pxn_(rng_), pxn_(rng_));
        }
      }
      if (!seen) continue;
      if (opt_.images) {  // the same view rendered, the features found by the tag detector
        const Transform X_RW = X_RO[j] * X_WO_.inverse();
        if (!tag_centres(*rig.r1, X_RC1, X_RW, vp.px1) || !tag_centres(*rig.r2, X_RC2, X_RW, vp.px2)) {
          ++undetected;
          continue;
        }
      }
      vp.X_RF = X_RC1 * rig.synth.X_FC1.inverse();
      vp.distance_mm = (X_RC1.translation() - X_RO[j].translation()).norm() * 1e3;
      vp.yaw_deg = yaw / kDeg;
      vp.pitch_deg = pitch / kDeg;
      vps[j].push_back(vp);
    }
  }
  if (undetected > 0) say(head_ + std::to_string(undetected) + " rendered vantage points without the tag in both images drawn again");
  return vps;
}

// A tag's centre: where its diagonals cross, in undistorted coordinates, put back through the lens.
bool Experiment::tag_centres(const CameraRenderer& r, const Transform& X_RC, const Transform& X_RW, std::array<Vec2, 3>& px) {
  const GrayImage img = r.render(part_.quads(X_RC.inverse() * X_RW), 160, opt_.noise_gray, image_rng_);
  int found = 0;
  for (const TagDetection& t : detector_.detect(img)) {
    if (t.id < 0 || t.id > 2) continue;
    std::array<Vec2, 4> xn;
    for (int c = 0; c < 4; ++c) {
      const auto u = r.camera().undistort(t.corners[c]);
      if (!u) return false;
      xn[c] = *u;
    }
    const Eigen::Vector3d l1 = xn[0].homogeneous().cross(xn[2].homogeneous());
    const Eigen::Vector3d l2 = xn[1].homogeneous().cross(xn[3].homogeneous());
    const Eigen::Vector3d x = l1.cross(l2);
    if (std::abs(x.z()) < 1e-12) return false;
    px[t.id] = r.camera().pixel_from_normalized(x.head<2>() / x.z());
    found |= 1 << t.id;
  }
  return found == 7;
}

// The chapter's GA on the first object position's stereo views only, run until its own data repeat
// within +-1 mm (the chapter's "satisfactory"), at most ga_runs times.
GaResult Experiment::run_ga(const Rig& rig, const std::vector<Vp>& first_position, BaselineResult& br) {
  StereoViews views;
  views.c1 = rig.c1;
  views.c2 = rig.c2;
  for (const Vp& vp : first_position) {
    views.X_RF.push_back(vp.X_RF);
    std::vector<std::pair<Vec2, Vec2>> pts;
    for (int i = 0; i < 3; ++i) pts.emplace_back(vp.px1[i], vp.px2[i]);
    views.pixels.push_back(pts);
  }
  GaOptions go;
  go.generations = opt_.ga_generations;
  const auto tg = std::chrono::steady_clock::now();
  GaResult ga;
  for (int run = 0; run < std::max(1, opt_.ga_runs); ++run) {
    go.seed = opt_.seed + static_cast<unsigned>(run);
    go.progress = [&](int g, double f) {
      if (g % 100 == 0) {
        char b[120];
        std::snprintf(b, sizeof b, "GA run %d, generation %d/%d, eq. (19) %.2f mm", run + 1, g, opt_.ga_generations, f * 1e3);
        say(head_ + b);
      }
    };
    const GaResult r = refine_ga(views, rig.cf.calib, go);
    if (!r.ok()) throw std::runtime_error(head_ + std::string("GA failed: ") + r.message);
    if (!ga.ok() || r.f_final_m < ga.f_final_m) ga = r;
    ++br.ga_runs;
    if (views_worst_repeat_m(views, ga.calib) <= 1e-3) break;
  }
  br.ga_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tg).count();
  br.ga_f_initial_mm = ga.f_initial_m * 1e3;
  br.ga_f_final_mm = ga.f_final_m * 1e3;
  return ga;
}

std::array<Calib, kVariants> Experiment::variants(const Rig& rig, const GaResult& ga) const {
  const RigCalibration &g = ga.calib, &cf = rig.cf.calib, &lsq = rig.lsq.calib;
  return {{
      {g.X_hand.at("C1"), g.X_hand.at("C2"), true, false},
      {g.X_hand.at("C1"), g.X_hand.at("C2"), false, false},
      {cf.X_hand.at("C1"), cf.X_hand.at("C2"), true, false},
      {lsq.X_hand.at("C1"), lsq.X_hand.at("C2"), true, true},
      {rig.synth.X_FC1, rig.synth.X_FC2, true, false},
      {rig.synth.X_FC1, rig.synth.X_FC2, true, true},
  }};
}

// Each variant's rig: its cameras (with or without distortion), X_C1C2.
std::vector<StereoTriangulator> Experiment::triangulators(const Rig& rig, const std::array<Calib, kVariants>& calib) {
  std::vector<StereoTriangulator> tri;
  for (int v = 0; v < kVariants; ++v) {
    PinholeCamera k1 = rig.c1, k2 = rig.c2;
    if (!calib[v].distortion) k1.dist = k2.dist = Distortion{};
    tri.emplace_back(StereoRig{k1, k2, calib[v].X_FC1.inverse() * calib[v].X_FC2});
  }
  return tri;
}

ObjectPositionResult Experiment::measure_position(const std::array<Calib, kVariants>& calib,
                                                  const std::vector<StereoTriangulator>& tri, const Transform& X_RO,
                                                  const std::vector<Vp>& vps, BaselineResult& br) const {
  ObjectPositionResult op;
  op.truth = to_pose(X_RO);
  for (const Vp& vp : vps) {
    VantageMeasurement m;
    m.distance_mm = vp.distance_mm;
    m.yaw_deg = vp.yaw_deg;
    m.pitch_deg = vp.pitch_deg;
    for (int v = 0; v < kVariants; ++v) m.pose[v] = measure_variant(calib[v], tri[v], vp);
    op.vps.push_back(m);
  }
  summarise(op, br);
  return op;
}

// Points by eq. (14) (as the chapter measured), the pose by eq. (16) and NLSF; for the stereo-fit
// variants the rigid model fitted to the 12 pixel coordinates of both cameras (ML under pixel noise),
// started from the points' NLSF pose.
ObjectPose Experiment::measure_variant(const Calib& calib, const StereoTriangulator& tri, const Vp& vp) const {
  TriangulationOptions to;
  to.method = TriangulationMethod::Linear;
  const StereoRig& rig = tri.rig();
  std::array<Vec3, 3> P;
  bool ok = true;
  for (int i = 0; i < 3; ++i) {
    const Triangulation t = tri.from_pixels(vp.px1[i], vp.px2[i], to);
    ok = ok && t.ok();
    P[i] = vp.X_RF * calib.X_FC1 * t.p_C1;
  }
  ObjectPose pose;
  if (ok) pose = object_pose_from_points(P, feat_);
  if (!ok || !calib.stereo_fit || !pose.ok()) return pose;
  const Transform X_RC1 = vp.X_RF * calib.X_FC1;
  const KukaFrame k{pose.nlsf.v[0], pose.nlsf.v[1], pose.nlsf.v[2], pose.nlsf.v[3], pose.nlsf.v[4], pose.nlsf.v[5]};
  const Transform X_C1O0 = X_RC1.inverse() * transform_from_kuka(k);
  std::vector<PoseView> views(2);
  views[0].camera = &rig.c1;
  views[1].camera = &rig.c2;
  views[1].X_CR = rig.X_C1C2.inverse();
  for (int i = 0; i < 3; ++i) {
    views[0].p_W.push_back(feat_[i]);
    views[0].px.push_back(vp.px1[i]);
    views[1].p_W.push_back(feat_[i]);
    views[1].px.push_back(vp.px2[i]);
  }
  const PnpResult fit = refine_multiview(views, X_C1O0, opt_.noise_px);
  if (fit.fit.ok()) {
    pose.nlsf = to_pose(X_RC1 * fit.fit.X);
  } else {
    pose.status = fit.fit.status;
    pose.message = "stereo pose fit: " + fit.fit.message;
  }
  return pose;
}

// Per variant: the chapter's repeatability (the largest |pose_k - pose_1| per coordinate), ISO 9283, and
// the baseline's worst of each.
void Experiment::summarise(ObjectPositionResult& op, BaselineResult& br) const {
  for (int v = 0; v < kVariants; ++v) {
    std::vector<PoseKuka> measured;
    for (const VantageMeasurement& m : op.vps)
      if (m.pose[v].ok()) measured.push_back(m.pose[v].nlsf);
    if (measured.size() < op.vps.size())
      say(head_ + "warning: " + std::to_string(op.vps.size() - measured.size()) + " vantage points without a pose (" +
          to_string(static_cast<Variant>(v)) + ")");
    for (std::size_t k = 1; k < measured.size(); ++k)
      for (int c = 0; c < 6; ++c) {
        const double e = c < 3 ? measured[k].v[c] - measured[0].v[c] : angle_diff_deg(measured[k].v[c], measured[0].v[c]);
        op.max_repeatability[v].v[c] = std::max(op.max_repeatability[v].v[c], std::abs(e));
      }
    op.iso[v] = iso9283(measured, op.truth);
    const PoseKuka& mr = op.max_repeatability[v];
    br.worst_repeat_mm[v] = std::max({br.worst_repeat_mm[v], mr.v[0], mr.v[1], mr.v[2]});
    br.worst_repeat_deg[v] = std::max({br.worst_repeat_deg[v], mr.v[3], mr.v[4], mr.v[5]});
    br.worst_rp_mm[v] = std::max(br.worst_rp_mm[v], op.iso[v].rp_mm);
    br.worst_rp_deg[v] = std::max(br.worst_rp_deg[v], op.iso[v].rp_deg_max());
    br.worst_ap_mm[v] = std::max(br.worst_ap_mm[v], op.iso[v].ap_mm);
    br.worst_ap_deg[v] = std::max(br.worst_ap_deg[v], op.iso[v].ap_deg_max());
  }
}

}  // namespace

ExperimentResult run_experiment(const ExperimentOptions& opt) { return Experiment(opt).run(); }

}  // namespace vgrip
