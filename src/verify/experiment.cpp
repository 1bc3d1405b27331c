#include "vgrip/verify/experiment.hpp"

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

namespace {

PoseKuka to_pose(const Transform& X) {
  const KukaFrame k = kuka_from_transform(X);
  return {{k.x_mm, k.y_mm, k.z_mm, k.a_deg, k.b_deg, k.c_deg}};
}

Transform from_params(const Eigen::Matrix<double, 6, 1>& p) {
  return make_transform(rotation_from_euler_zyx({p[3], p[4], p[5]}), p.head<3>());
}

double angle_diff_deg(double a, double b) { return wrap_angle((a - b) * kDeg) / kDeg; }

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
  if (e1.norm() < 1e-9 || z.norm() < 1e-12 || !P[0].allFinite() || !P[1].allFinite() || !P[2].allFinite()) return out;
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
  out.ok = p.allFinite();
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

ExperimentResult run_experiment(const ExperimentOptions& opt) {
  if (opt.baselines.empty() || !(opt.feature_size >= 0.01 && opt.feature_size <= 0.5) || opt.object_positions < 1 || opt.vantage_points < 2 || opt.noise_px < 0 ||
      !(opt.min_distance > 0 && opt.min_distance < opt.max_distance) || opt.calibration_stations < 3)
    throw std::invalid_argument("verify: baselines, a feature size of 0.01 .. 0.5 m, >= 1 object position, >= 2 vantage points, >= 3 calibration "
                                "stations, 0 < min distance < max distance");
  for (double b : opt.baselines)
    if (!(b >= 0.05 && b <= 1.0)) throw std::invalid_argument("verify: a baseline outside 0.05 .. 1 m");
  const auto t0 = std::chrono::steady_clock::now();
  const auto say = [&](const std::string& s) {
    if (opt.progress) opt.progress(s);
  };
  ExperimentResult res;
  res.options = opt;
  // With images: a box whose top face carries a small AprilTag centred on each feature (ids 0, 1, 2); a
  // feature's pixel is its tag's centre, found by the tag detector in the rendered images.
  const std::array<Vec3, 3> feat = experiment_features_O(opt.feature_size);
  const double k = opt.feature_size / 0.12, tag_size = 0.025 * k;
  BoxPartModel part = BoxPartModel::with_tags(k * Vec3(0.18, 0.15, 0.05), 0, 0.5);
  const Transform X_WO = make_transform(Mat3::Identity(), Vec3(0, 0, 0.5 * part.size.z()));  // O on the top face
  part.tags.clear();
  for (int i = 0; i < 3; ++i) {
    TagPlacement t;
    t.id = i;
    t.texture = apriltag_36h11_texture(i, 10);
    t.size = tag_size;
    t.X_WT = X_WO * make_transform(Vec3(1, -1, -1).asDiagonal().toDenseMatrix(), feat[i]);  // x right, y down, z into the part
    part.tags.push_back(t);
  }
  const Vec3 centre_O = (feat[0] + feat[1] + feat[2]) / 3.0;
  res.features_O = feat;
  TagDetector detector;
  std::mt19937 image_rng(opt.seed + 7);
  std::mt19937 rng(opt.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> pxn(0.0, 1.0);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };

  for (double baseline : opt.baselines) {
    BaselineResult br;
    br.baseline = baseline;
    char hb[96];
    std::snprintf(hb, sizeof hb, "baseline %.0f mm: ", baseline * 1e3);
    const std::string head = hb;
    // The rig and its calibration data: a chessboard seen from stations around 400 mm.
    SynthOptions so;
    so.poses = opt.calibration_stations;
    so.noise_px = opt.noise_px;
    so.robot_noise_mm = opt.robot_noise_mm;
    so.robot_noise_deg = opt.robot_noise_deg;
    so.baseline = baseline;
    so.distance = opt.focus;
    so.seed = opt.seed + static_cast<unsigned>(std::lround(baseline * 1e3));
    const SynthDataset synth = make_synth_dataset(so);
    const PinholeCamera c1 = synth.data.cameras.at("C1"), c2 = synth.data.cameras.at("C2");
    std::unique_ptr<CameraRenderer> r1, r2;
    if (opt.images) r1 = std::make_unique<CameraRenderer>(c1), r2 = std::make_unique<CameraRenderer>(c2);
    int undetected = 0;
    // With images the calibration's corners too come from rendered views of the chessboard, through the
    // detector (and put in one order: the 8x6 board looks the same turned 180 deg).
    CalibDataset cal = synth.data;
    if (opt.images) {
      const auto texture = chessboard_texture(cal.target.cols, cal.target.rows, 16);
      std::vector<std::set<std::string>> detected(cal.stations.size());
      int missed = 0;
      for (std::size_t k = 0; k < cal.stations.size(); ++k)
        for (const auto& [name, r] : {std::pair{"C1", r1.get()}, {"C2", r2.get()}}) {
          const Transform X_CT = (synth.X_RF_true[k] * synth.hand(name)).inverse() * synth.X_RT;
          const GrayImage img = r->render({chessboard_quad(cal.target.cols, cal.target.rows, cal.target.square, X_CT, texture)}, 128,
                                          opt.noise_gray, image_rng);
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
      say(head + "calibration corners detected in " + std::to_string(2 * cal.stations.size() - missed) + " of " +
          std::to_string(2 * cal.stations.size()) + " rendered chessboard views");
    }
    // The chapter calibrated each camera on its own: its closed form gets each camera's own PnP, not the
    // pair's bundle that `vgrip calibrate` now feeds the closed forms.
    const ClosedFormRig cf = calibrate_closed_form(cal, opt.method, false, TargetPoses::Mono);
    if (!cf.ok()) throw std::runtime_error(head + "closed-form hand-eye failed: " + cf.message);
    LsqOptions lo;
    if (opt.robot_noise_mm > 0 && opt.robot_noise_deg > 0) lo.robot_sigma_mm = opt.robot_noise_mm, lo.robot_sigma_deg = opt.robot_noise_deg;
    const LsqResult lsq = refine_lsq(cal, cf.calib, lo);
    if (!lsq.ok) throw std::runtime_error(head + std::string("least squares failed: ") + lsq.message);
    br.lsq_rms_px = lsq.final_rms_px;
    say(head + "closed form (" + to_string(opt.method) + ") and least squares done");

    // Object positions on the table (the board's place), turned and tilted a little, and the vantage points.
    const Transform X_C1C2_true = synth.X_FC1.inverse() * synth.X_FC2;
    struct Vp {
      Transform X_RF;
      std::array<Vec2, 3> px1, px2;
      double distance_mm, yaw_deg, pitch_deg;
    };
    std::vector<std::vector<Vp>> vps(static_cast<std::size_t>(opt.object_positions));
    std::vector<Transform> X_RO(static_cast<std::size_t>(opt.object_positions));
    for (int j = 0; j < opt.object_positions; ++j) {
      const double ang = 2 * M_PI * j / opt.object_positions;
      X_RO[j] = make_transform(rotation_from_euler_zyx({uniform(-0.6, 0.6), uniform(-0.1, 0.1), uniform(-0.1, 0.1)}),
                               Vec3(1.2 + 0.12 * std::cos(ang), -0.05 + 0.12 * std::sin(ang), 0.02));
      const Vec3 centre_R = X_RO[j] * centre_O;
      for (int tries = 0; static_cast<int>(vps[j].size()) < opt.vantage_points; ++tries) {
        if (tries > 100000)
          throw std::runtime_error(head + "cannot place vantage points that see the object" +
                                   (opt.images ? " with a whole tag around each feature in both views: try a smaller feature size (0.06 m fits)" : ""));
        const double yaw = uniform(opt.min_yaw_deg, opt.max_yaw_deg) * kDeg;
        const double pitch = uniform(opt.min_pitch_deg, opt.max_pitch_deg) * kDeg;
        const double d = uniform(opt.min_distance, opt.max_distance);
        const Transform X_RC1 = vantage_camera(centre_R, yaw, pitch, uniform(-10, 10) * kDeg, d, X_C1C2_true);
        const Transform X_RC2 = X_RC1 * X_C1C2_true;
        Vp vp;
        bool seen = true;
        // With images a whole tag, white border included, must be in both views around each feature.
        const double margin = 10 + (opt.images ? 0.8 * tag_size * c1.intr.fx / std::max(0.1, d) : 0.0);
        for (int i = 0; i < 3 && seen; ++i) {
          const auto a = c1.project(X_RC1.inverse() * (X_RO[j] * feat[i]));
          const auto b = c2.project(X_RC2.inverse() * (X_RO[j] * feat[i]));
          seen = a && b && c1.in_image(*a, margin) && c2.in_image(*b, margin);
          if (seen) {
            vp.px1[i] = *a + opt.noise_px * Vec2(pxn(rng), pxn(rng));
            vp.px2[i] = *b + opt.noise_px * Vec2(pxn(rng), pxn(rng));
          }
        }
        if (!seen) continue;
        if (opt.images) {  // the same view rendered, the features found by the tag detector
          const Transform X_RW = X_RO[j] * X_WO.inverse();
          // A tag's centre: where its diagonals cross, in undistorted coordinates, put back through the lens.
          const auto centres = [&](const CameraRenderer& r, const Transform& X_RC, std::array<Vec2, 3>& px) {
            const GrayImage img = r.render(part.quads(X_RC.inverse() * X_RW), 160, opt.noise_gray, image_rng);
            int found = 0;
            for (const TagDetection& t : detector.detect(img)) {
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
          };
          if (!centres(*r1, X_RC1, vp.px1) || !centres(*r2, X_RC2, vp.px2)) {
            ++undetected;
            continue;
          }
        }
        vp.X_RF = X_RC1 * synth.X_FC1.inverse();
        vp.distance_mm = (X_RC1.translation() - X_RO[j].translation()).norm() * 1e3;
        vp.yaw_deg = yaw / kDeg;
        vp.pitch_deg = pitch / kDeg;
        vps[j].push_back(vp);
      }
    }

    if (undetected > 0) say(head + std::to_string(undetected) + " rendered vantage points without the tag in both images drawn again");
    // The chapter's GA on the first object position's stereo views only.
    StereoViews views;
    views.c1 = c1;
    views.c2 = c2;
    for (const Vp& vp : vps[0]) {
      views.X_RF.push_back(vp.X_RF);
      std::vector<std::pair<Vec2, Vec2>> pts;
      for (int i = 0; i < 3; ++i) pts.emplace_back(vp.px1[i], vp.px2[i]);
      views.pixels.push_back(pts);
    }
    GaOptions go;
    go.generations = opt.ga_generations;
    const auto tg = std::chrono::steady_clock::now();
    GaResult ga;
    for (int run = 0; run < std::max(1, opt.ga_runs); ++run) {
      go.seed = opt.seed + static_cast<unsigned>(run);
      go.progress = [&](int g, double f) {
        if (g % 100 == 0) {
          char b[120];
          std::snprintf(b, sizeof b, "GA run %d, generation %d/%d, eq. (19) %.2f mm", run + 1, g, opt.ga_generations, f * 1e3);
          say(head + b);
        }
      };
      const GaResult r = refine_ga(views, cf.calib, go);
      if (!r.ok) throw std::runtime_error(head + std::string("GA failed: ") + r.message);
      if (!ga.ok || r.f_final_m < ga.f_final_m) ga = r;
      ++br.ga_runs;
      if (views_worst_repeat_m(views, ga.calib) <= 1e-3) break;  // the chapter's "satisfactory"
    }
    br.ga_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tg).count();
    br.ga_f_initial_mm = ga.f_initial_m * 1e3;
    br.ga_f_final_mm = ga.f_final_m * 1e3;

    // The variants: hand-eye frames, and whether the measurement knows the lenses' distortion.
    struct Calib {
      Transform X_FC1, X_FC2;
      bool distortion, stereo_fit;
    };
    const Calib calib[kVariants] = {
        {ga.calib.X_hand.at("C1"), ga.calib.X_hand.at("C2"), true, false},
        {ga.calib.X_hand.at("C1"), ga.calib.X_hand.at("C2"), false, false},
        {cf.calib.X_hand.at("C1"), cf.calib.X_hand.at("C2"), true, false},
        {lsq.calib.X_hand.at("C1"), lsq.calib.X_hand.at("C2"), true, true},
        {synth.X_FC1, synth.X_FC2, true, false},
        {synth.X_FC1, synth.X_FC2, true, true},
    };
    TriangulationOptions to;
    to.method = TriangulationMethod::Linear;  // eq. (14), as the chapter measured
    std::vector<StereoTriangulator> tri;  // each variant's rig: its cameras (with or without distortion), X_C1C2
    for (int v = 0; v < kVariants; ++v) {
      PinholeCamera k1 = c1, k2 = c2;
      if (!calib[v].distortion) k1.dist = k2.dist = Distortion{};
      tri.emplace_back(StereoRig{k1, k2, calib[v].X_FC1.inverse() * calib[v].X_FC2});
    }
    for (int v = 0; v < kVariants; ++v) {
      br.hand_eye_err_mm[v][0] = position_error_mm(calib[v].X_FC1, synth.X_FC1);
      br.hand_eye_err_mm[v][1] = position_error_mm(calib[v].X_FC2, synth.X_FC2);
      br.hand_eye_err_deg[v][0] = rotation_error_deg(calib[v].X_FC1, synth.X_FC1);
      br.hand_eye_err_deg[v][1] = rotation_error_deg(calib[v].X_FC2, synth.X_FC2);
    }
    for (int j = 0; j < opt.object_positions; ++j) {
      ObjectPositionResult op;
      op.truth = to_pose(X_RO[j]);
      for (const Vp& vp : vps[j]) {
        VantageMeasurement m;
        m.distance_mm = vp.distance_mm;
        m.yaw_deg = vp.yaw_deg;
        m.pitch_deg = vp.pitch_deg;
        for (int v = 0; v < kVariants; ++v) {
          const StereoRig& rig = tri[v].rig();
          std::array<Vec3, 3> P;
          bool ok = true;
          for (int i = 0; i < 3; ++i) {
            const Triangulation t = tri[v].from_pixels(vp.px1[i], vp.px2[i], to);
            ok = ok && t.ok();
            P[i] = vp.X_RF * calib[v].X_FC1 * t.p_C1;
          }
          if (ok) m.pose[v] = object_pose_from_points(P, feat);
          if (ok && calib[v].stereo_fit && m.pose[v].ok) {
            // vgrip: the rigid model fitted to the 12 pixel coordinates of both cameras (ML under pixel
            // noise), started from the points' NLSF pose.
            const Transform X_RC1 = vp.X_RF * calib[v].X_FC1;
            const KukaFrame k{m.pose[v].nlsf.v[0], m.pose[v].nlsf.v[1], m.pose[v].nlsf.v[2],
                              m.pose[v].nlsf.v[3], m.pose[v].nlsf.v[4], m.pose[v].nlsf.v[5]};
            const Transform X_C1O0 = X_RC1.inverse() * transform_from_kuka(k);
            std::vector<PoseView> views2(2);
            views2[0].camera = &rig.c1;
            views2[1].camera = &rig.c2;
            views2[1].X_CR = rig.X_C1C2.inverse();
            for (int i = 0; i < 3; ++i) {
              views2[0].p_W.push_back(feat[i]);
              views2[0].px.push_back(vp.px1[i]);
              views2[1].p_W.push_back(feat[i]);
              views2[1].px.push_back(vp.px2[i]);
            }
            const PnpResult fit = refine_multiview(views2, X_C1O0, opt.noise_px);
            if (fit.fit.ok()) {
              m.pose[v].nlsf = to_pose(X_RC1 * fit.fit.X);
            } else {
              m.pose[v].ok = false;
            }
          }
        }
        op.vps.push_back(m);
      }
      for (int v = 0; v < kVariants; ++v) {
        std::vector<PoseKuka> measured;
        for (const VantageMeasurement& m : op.vps)
          if (m.pose[v].ok) measured.push_back(m.pose[v].nlsf);
        if (measured.size() < op.vps.size())
          say(head + "warning: " + std::to_string(op.vps.size() - measured.size()) + " vantage points without a pose (" +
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
      br.ops.push_back(std::move(op));
    }
    char b[200];
    std::snprintf(b, sizeof b, "measured; RP (distortion, GA) %.2f mm %.2f deg, vgrip %.2f mm %.2f deg, true calibration %.2f mm %.2f deg",
                  br.worst_rp_mm[0], br.worst_rp_deg[0], br.worst_rp_mm[3], br.worst_rp_deg[3], br.worst_rp_mm[5], br.worst_rp_deg[5]);
    say(head + b);
    res.baselines.push_back(std::move(br));
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace vgrip
