#include "vgrip/bench/calib_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <random>

#include "timing.hpp"
#include "vgrip/calib/calibrate.hpp"
#include "vgrip/calib/intrinsics.hpp"
#include "vgrip/calib/station_plan.hpp"
#include "vgrip/calib/synth.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/geometry/units.hpp"

namespace vgrip::bench {

namespace {


struct Errors {
  std::vector<double> deg, mm;
  void add(const Transform& est, const Transform& gt) {
    deg.push_back(rotation_distance(est.linear(), gt.linear()) / kDeg);
    mm.push_back((est.translation() - gt.translation()).norm() * 1e3);
  }
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(q * (v.size() - 1) + 0.5)))];
}

void to_cv(const Transform& X, cv::Mat& R, cv::Mat& t) {
  R = cv::Mat(3, 3, CV_64F);
  t = cv::Mat(3, 1, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R.at<double>(r, c) = X.linear()(r, c);
    t.at<double>(r) = X.translation()[r];
  }
}

// cv::calibrateHandEye's inputs from vgrip stations.
struct CvStations {
  std::vector<cv::Mat> Rg, tg, Rc, tc;
  explicit CvStations(const std::vector<HandEyeStation>& st) {
    for (const HandEyeStation& s : st) {
      cv::Mat a, b, c, d;
      to_cv(s.X_RF, a, b);
      to_cv(s.X_CT, c, d);
      Rg.push_back(a);
      tg.push_back(b);
      Rc.push_back(c);
      tc.push_back(d);
    }
  }
};

std::vector<HandEyeStation> stations_of(const SynthDataset& s, const std::string& cam) {
  const auto poses = target_poses(s.data, cam);
  std::vector<HandEyeStation> st;
  for (std::size_t k = 0; k < poses.size(); ++k)
    if (poses[k]) st.push_back({s.data.stations[k].X_RF, *poses[k]});
  return st;
}

// The accuracy table over opt.trials seeded trials, stations drawn at random or planned.
void accuracy_table(const CalibBenchOptions& opt, bool planned) {
  std::map<std::string, Errors> err;
  int kept = 0;  // checked trials that kept the refinement
  const std::vector<std::string> order = {"tsai", "park", "daniilidis", "tsai (mono poses)", "park (mono poses)",
                                          "daniilidis (mono poses)", "opencv tsai", "opencv park", "opencv daniilidis",
                                          "lsq", "default (checked)", "ga (chapter)", "lsq robot-noise, true priors",
                                          "lsq robot-noise, estimated", "lsq robot-noise, as recorded", "park robot-noise",
                                          "station X_C1T mono PnP", "station X_C1T stereo"};
  for (int trial = 0; trial < opt.trials; ++trial) {
    if (opt.progress && (trial % 10 == 0 || trial + 1 == opt.trials))
      std::fprintf(stderr, "bench calib (%s stations): trial %d/%d\n", planned ? "planned" : "random", trial + 1, opt.trials);
    SynthOptions so;
    so.seed = 1000 + trial;
    so.poses = opt.stations;
    so.planned = planned;
    const SynthDataset s = make_synth_dataset(so);
    std::optional<RigCalibration> park;
    for (HandEyeMethod m : {HandEyeMethod::Tsai, HandEyeMethod::Park, HandEyeMethod::Daniilidis}) {
      const ClosedFormRig cf = calibrate_closed_form(s.data, m);
      if (!cf.ok()) continue;
      err[to_string(m)].add(cf.calib.X_hand.at("C1"), s.X_FC1);
      err[to_string(m)].add(cf.calib.X_hand.at("C2"), s.X_FC2);
      if (m == HandEyeMethod::Park) park = cf.calib;
      const ClosedFormRig mono = calibrate_closed_form(s.data, m, false, TargetPoses::Mono);
      if (!mono.ok()) continue;
      err[std::string(to_string(m)) + " (mono poses)"].add(mono.calib.X_hand.at("C1"), s.X_FC1);
      err[std::string(to_string(m)) + " (mono poses)"].add(mono.calib.X_hand.at("C2"), s.X_FC2);
    }
    // The closed forms' inputs: each station's board pose in camera 1 against the truth.
    for (auto [name, mode] : {std::pair{"station X_C1T mono PnP", TargetPoses::Mono}, {"station X_C1T stereo", TargetPoses::Stereo}}) {
      const StationPoses sp = station_target_poses(s.data, mode);
      for (std::size_t k = 0; k < s.data.stations.size(); ++k)
        if (sp.X_CT.at("C1")[k]) err[name].add(*sp.X_CT.at("C1")[k], (s.X_RF_true[k] * s.X_FC1).inverse() * s.X_RT);
    }
    // OpenCV on the same target poses, camera 1.
    const CvStations cs(stations_of(s, "C1"));
    for (auto [name, m] : {std::pair{"opencv tsai", cv::CALIB_HAND_EYE_TSAI}, {"opencv park", cv::CALIB_HAND_EYE_PARK},
                           {"opencv daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS}}) {
      cv::Mat R, t;
      cv::calibrateHandEye(cs.Rg, cs.tg, cs.Rc, cs.tc, R, t, m);
      Transform X = Transform::Identity();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) X.linear()(r, c) = R.at<double>(r, c);
        X.translation()[r] = t.at<double>(r);
      }
      X.linear() = nearest_rotation(X.linear());
      err[name].add(X, s.X_FC1);
    }
    if (!park) continue;
    const LsqResult l = refine_lsq(s.data, *park);
    if (l.ok()) {
      err["lsq"].add(l.calib.X_hand.at("C1"), s.X_FC1);
      err["lsq"].add(l.calib.X_hand.at("C2"), s.X_FC2);
    }
    if (trial < opt.checked_trials) {
      const RigResult r = calibrate_rig(s.data);
      kept += r.ok() && r.refinement_kept;
      if (r.ok()) {
        err["default (checked)"].add(r.calib.X_hand.at("C1"), s.X_FC1);
        err["default (checked)"].add(r.calib.X_hand.at("C2"), s.X_FC2);
      }
    }
    if (trial < opt.ga_trials) {
      const GaResult g = refine_ga(s.data, *park);
      if (g.ok()) {
        err["ga (chapter)"].add(g.calib.X_hand.at("C1"), s.X_FC1);
        err["ga (chapter)"].add(g.calib.X_hand.at("C2"), s.X_FC2);
      }
    }
    SynthOptions noisy = so;
    noisy.robot_noise_mm = 0.1;
    noisy.robot_noise_deg = 0.01;
    const SynthDataset sn = make_synth_dataset(noisy);
    const ClosedFormRig pn = calibrate_closed_form(sn.data, HandEyeMethod::Park);
    if (pn.ok()) {
      err["park robot-noise"].add(pn.calib.X_hand.at("C1"), sn.X_FC1);
      LsqOptions lo;
      lo.robot_sigma_mm = 0.1;
      lo.robot_sigma_deg = 0.01;
      const LsqResult ln = refine_lsq(sn.data, pn.calib, lo);
      if (ln.ok()) err["lsq robot-noise, true priors"].add(ln.calib.X_hand.at("C1"), sn.X_FC1);
      const LsqResult le = refine_lsq(sn.data, pn.calib);
      if (le.ok()) err["lsq robot-noise, estimated"].add(le.calib.X_hand.at("C1"), sn.X_FC1);
      LsqOptions rec;
      rec.estimate_robot_noise = false;
      const LsqResult lr = refine_lsq(sn.data, pn.calib, rec);
      if (lr.ok()) err["lsq robot-noise, as recorded"].add(lr.calib.X_hand.at("C1"), sn.X_FC1);
    }
  }
  std::cout << "\naccuracy over " << opt.trials << " trials, " << opt.stations << (planned ? " planned" : " random")
            << " stations, 0.5 px, fx 2160 px, 8x6 board (errors of X_FC1 and X_FC2 pooled; OpenCV: X_FC1)\n";
  std::cout << "(closed forms on the stereo pair's bundled station poses unless 'mono poses': each camera's own PnP, as OpenCV gets;\n"
               " 'default (checked)': calibrate_rig as `vgrip calibrate hand-eye` runs it, on the first "
            << opt.checked_trials << " trials (" << kept << " kept the refinement, the rest the closed form);\n 'robot-noise': the same stations with 0.1 mm / 0.01 deg per axis on the robot, X_FC1)\n";
  std::cout << std::left << std::setw(28) << "method" << std::right << std::setw(8) << "n" << std::setw(12)
            << "med deg" << std::setw(12) << "p95 deg" << std::setw(12) << "max deg" << std::setw(12) << "med mm"
            << std::setw(12) << "p95 mm" << std::setw(12) << "max mm" << "\n";
  for (const std::string& name : order) {
    const Errors& e = err[name];
    std::cout << std::left << std::setw(28) << name << std::right << std::setw(8) << e.deg.size() << std::fixed
              << std::setprecision(3) << std::setw(12) << quantile(e.deg, 0.5) << std::setw(12) << quantile(e.deg, 0.95)
              << std::setw(12) << quantile(e.deg, 1.0) << std::setw(12) << quantile(e.mm, 0.5) << std::setw(12)
              << quantile(e.mm, 0.95) << std::setw(12) << quantile(e.mm, 1.0) << "\n";
  }
}

// The board's points that a camera sees at each pose (in front, 2 px inside the image), with Gaussian
// noise: what a ChArUco detector gives of a board that overhangs the image.
std::vector<BoardView> seen_views(const PinholeCamera& cam, const std::vector<Vec3>& points, const std::vector<Transform>& X_CT,
                                  double noise_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, noise_px);
  std::vector<BoardView> out;
  for (const Transform& X : X_CT) {
    BoardView v;
    for (std::size_t j = 0; j < points.size(); ++j) {
      const Vec3 p = X * points[j];
      const auto uv = p.z() > 0 ? cam.project(p) : std::nullopt;
      if (!uv || !cam.in_image(*uv, 2)) continue;
      v.ids.push_back(static_cast<int>(j));
      v.px.push_back(*uv + Vec2(g(rng), g(rng)));
    }
    if (v.ids.size() >= kMinViewPoints) out.push_back(std::move(v));
  }
  return out;
}

// cv::calibrateCamera on the same views: its K.
cv::Mat cv_intrinsics(const PinholeCamera& cam, const std::vector<Vec3>& points, const std::vector<BoardView>& views) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const BoardView& v : views) {
    obj.emplace_back();
    img.emplace_back();
    for (std::size_t j = 0; j < v.ids.size(); ++j) {
      const Vec3& p = points[v.ids[j]];
      obj.back().emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
      img.back().emplace_back(static_cast<float>(v.px[j].x()), static_cast<float>(v.px[j].y()));
    }
  }
  cv::Mat K, D;
  std::vector<cv::Mat> rv, tv;
  cv::calibrateCamera(obj, img, cv::Size(cam.width, cam.height), K, D, rv, tv);
  return K;
}

// Camera calibration over seeded trials: vgrip's bundle next to cv::calibrateCamera on the same corners,
// clean and with 5 % of one view's corners moved 5 px; then views as `vgrip calibrate plan --intrinsics`
// lays them out, of the same board and of a 12x9 ChArUco board around it that overhangs the image.
void intrinsics_table(const CalibBenchOptions& opt) {
  PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.intr = {610.0, 604.0, 0.0, 322.5, 236.0};
  cam.dist = {-0.21, 0.08, 0.0012, -0.0008, -0.01};
  const ChessboardTarget board{9, 6, 0.025};
  std::map<std::string, std::vector<double>> f_pct, pp_px;
  std::vector<double> t_vgrip, t_cv;
  const std::vector<std::string> rows = {"vgrip", "opencv", "vgrip, moved corners", "opencv, moved corners",
                                         "vgrip, planned", "opencv, planned", "vgrip, planned ChArUco 24x18",
                                         "opencv, planned ChArUco 24x18"};
  IntrinsicsPlanOptions po;
  po.max_tilt_deg = 40;
  const std::vector<Transform> planned = plan_intrinsic_views(board, cam, po);
  // A 24x18 ChArUco board (25 x 19 squares of 25 mm: 0.63 x 0.48 m, A1 paper) with the 9x6 board's
  // corners at its middle: at the plan's distance it overhangs the image in every view.
  const CalibBoard charuco{BoardPattern::Charuco, 24, 18, 0.025, 0.018};
  std::vector<Vec3> charuco_points = charuco.points();
  for (Vec3& p : charuco_points) p -= Vec3(8.5 * 0.025, 7.0 * 0.025, 0);
  const auto add = [&](const std::string& name, double fx, double fy, double cx, double cy) {
    f_pct[name].push_back(50 * (std::abs(fx - cam.intr.fx) / cam.intr.fx + std::abs(fy - cam.intr.fy) / cam.intr.fy));
    pp_px[name].push_back(std::hypot(cx - cam.intr.cx, cy - cam.intr.cy));
  };
  for (int trial = 0; trial < opt.trials; ++trial) {
    if (opt.progress && (trial % 10 == 0 || trial + 1 == opt.trials))
      std::fprintf(stderr, "bench calib (camera): trial %d/%d\n", trial + 1, opt.trials);
    for (const bool big : {false, true}) {
      const std::vector<Vec3>& pts = big ? charuco_points : board.corners();
      const std::vector<BoardView> views = seen_views(cam, pts, planned, 0.5, 5000 + trial);
      const std::string tag = big ? ", planned ChArUco 24x18" : ", planned";
      const IntrinsicsResult r = calibrate_intrinsics(pts, cam.width, cam.height, views);
      if (r.ok()) add("vgrip" + tag, r.camera.intr.fx, r.camera.intr.fy, r.camera.intr.cx, r.camera.intr.cy);
      const cv::Mat K = cv_intrinsics(cam, pts, views);
      add("opencv" + tag, K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2));
    }
    SynthViewsOptions so;
    so.seed = 2000 + trial;
    so.distance = 0.3;
    const SynthViews v = make_synth_views(cam, board, so);
    std::vector<std::vector<Vec2>> moved = v.pixels;
    for (std::size_t j = 0; j < moved[4].size(); j += 20) moved[4][j] += Vec2(5.0 * std::cos(j), 5.0 * std::sin(j));
    for (bool bad : {false, true}) {
      const auto& px = bad ? moved : v.pixels;
      const std::string tag = bad ? ", moved corners" : "";
      const auto t0 = std::chrono::steady_clock::now();
      const IntrinsicsResult r = calibrate_intrinsics(board, cam.width, cam.height, px);
      const auto t1 = std::chrono::steady_clock::now();
      std::vector<BoardView> whole;
      for (const auto& view : px) whole.push_back(whole_view(view));
      const cv::Mat K = cv_intrinsics(cam, board.corners(), whole);
      const auto t2 = std::chrono::steady_clock::now();
      if (!bad) {
        t_vgrip.push_back(std::chrono::duration<double>(t1 - t0).count() * 1e3);
        t_cv.push_back(std::chrono::duration<double>(t2 - t1).count() * 1e3);
      }
      if (r.ok()) add("vgrip" + tag, r.camera.intr.fx, r.camera.intr.fy, r.camera.intr.cx, r.camera.intr.cy);
      add("opencv" + tag, K.at<double>(0, 0), K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2));
    }
  }
  std::cout << "\ncamera calibration over " << opt.trials << " trials: 640x480, fx 610, k1 -0.21, 9x6 board of 25 mm at 0.24-0.36 m,\n"
            << "15 views tilted up to 40 deg, 0.5 px; 'moved corners': 5 % of view 5's corners moved 5 px;\n"
            << "'planned': the 15 views of `calibrate plan --intrinsics` (tilt 40 deg, the 9x6 board at half the image's width),\n"
            << "of that board, and of a 24x18 ChArUco board of 25 mm around it, the corners in the image kept (what a ChArUco\n"
            << "detector finds: " << seen_views(cam, charuco_points, planned, 0, 0).size() << " views)\n";
  std::cout << std::left << std::setw(32) << "method" << std::right << std::setw(8) << "n" << std::setw(12) << "med f %"
            << std::setw(12) << "p95 f %" << std::setw(12) << "med pp px" << std::setw(12) << "p95 pp px" << "\n";
  for (const std::string& name : rows)
    std::cout << std::left << std::setw(32) << name << std::right << std::setw(8) << f_pct[name].size() << std::fixed
              << std::setprecision(3) << std::setw(12) << quantile(f_pct[name], 0.5) << std::setw(12) << quantile(f_pct[name], 0.95)
              << std::setw(12) << quantile(pp_px[name], 0.5) << std::setw(12) << quantile(pp_px[name], 0.95) << "\n";
  const double a = quantile(t_vgrip, 0.5), b = quantile(t_cv, 0.5);
  std::cout << std::left << std::setw(32) << "time per call (ms, median)" << std::right << std::setw(12) << a << " vgrip"
            << std::setw(12) << b << " opencv" << std::setw(9) << std::setprecision(2) << a / b << "x\n";
}

}  // namespace

void run_calib_bench(const CalibBenchOptions& opt) {
  std::cout << "stations: random = tilt and roll drawn inside 30 and +-35 deg; planned = plan_board_views at those limits\n";
  intrinsics_table(opt);
  if (opt.intrinsics_only) return;
  accuracy_table(opt, false);
  accuracy_table(opt, true);
  // Time per call at 20 stations, vgrip next to OpenCV in the same run.
  SynthOptions so;
  so.poses = 20;
  so.seed = 99;
  const SynthDataset s = make_synth_dataset(so);
  const std::vector<HandEyeStation> st = stations_of(s, "C1");
  const CvStations cs(st);
  std::cout << "\ntime per call at 20 stations (one camera; ms)\n";
  std::cout << std::left << std::setw(28) << "method" << std::right << std::setw(12) << "vgrip" << std::setw(12)
            << "opencv" << std::setw(10) << "ratio\n";
  for (auto [m, cm] : {std::pair{HandEyeMethod::Tsai, cv::CALIB_HAND_EYE_TSAI}, {HandEyeMethod::Park, cv::CALIB_HAND_EYE_PARK},
                       {HandEyeMethod::Daniilidis, cv::CALIB_HAND_EYE_DANIILIDIS}}) {
    const double a = time_per_call_ns([&] { return solve_hand_eye(st, m).X(0, 3); }, opt.min_time_s, 3) * 1e-6;
    const double b = time_per_call_ns(
                         [&] {
                           cv::Mat R, t;
                           cv::calibrateHandEye(cs.Rg, cs.tg, cs.Rc, cs.tc, R, t, cm);
                           return t.at<double>(0);
                         },
                         opt.min_time_s, 3) * 1e-6;
    std::cout << std::left << std::setw(28) << to_string(m) << std::right << std::fixed << std::setprecision(3)
              << std::setw(12) << a << std::setw(12) << b << std::setw(9) << std::setprecision(2) << a / b << "x\n";
  }
  const RigCalibration init = calibrate_closed_form(s.data, HandEyeMethod::Park).calib;
  std::cout << std::left << std::setw(28) << "station poses, mono PnP" << std::right << std::setw(12) << std::setprecision(3)
            << time_per_call_ns([&] { return station_target_poses(s.data, TargetPoses::Mono).X_CT.size(); }, opt.min_time_s, 3) * 1e-6
            << "   (both cameras, 20 stations)\n";
  std::cout << std::left << std::setw(28) << "station poses, stereo" << std::right << std::setw(12)
            << time_per_call_ns([&] { return station_target_poses(s.data, TargetPoses::Stereo).X_CT.size(); }, opt.min_time_s, 3) * 1e-6
            << "   (PnP, then the pair's bundle)\n";
  auto wall = [](const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3;
  };
  std::cout << std::left << std::setw(28) << "lsq (2 cameras)" << std::right << std::setw(12)
            << wall([&] { refine_lsq(s.data, init); }) << "   (the robot's and the corners' noise estimated)\n";
  if (opt.checked_trials > 0)
    std::cout << std::left << std::setw(28) << "default (checked)" << std::right << std::setw(12)
              << wall([&] { calibrate_rig(s.data); }) << "   (3 closed forms, lsq, 2 x 20 held-out runs)\n";
  SynthOptions sno = so;
  sno.robot_noise_mm = 0.1;
  sno.robot_noise_deg = 0.01;
  const SynthDataset sn = make_synth_dataset(sno);
  const RigCalibration init_n = calibrate_closed_form(sn.data, HandEyeMethod::Park).calib;
  LsqOptions lo;
  lo.robot_sigma_mm = 0.1;
  lo.robot_sigma_deg = 0.01;
  double sigma = 0;
  const double t_priors = wall([&] { sigma = refine_lsq(sn.data, init_n, lo).pixel_sigma; });
  std::cout << std::left << std::setw(28) << "lsq, robot priors given" << std::right << std::setw(12) << t_priors
            << "   (pixel noise estimated " << std::setprecision(3) << sigma << " px; true 0.5)\n";
  std::cout << std::left << std::setw(28) << "ga (2 cameras, 300 gen)" << std::right << std::setw(12)
            << wall([&] { refine_ga(s.data, init); }) << "\n";
}

void add_calib_bench(CLI::App& bench, int& exit_code) {
  auto opt = std::make_shared<CalibBenchOptions>();
  CLI::App* c = bench.add_subcommand("calib", "Hand-eye accuracy over seeded trials and time next to cv::calibrateHandEye");
  c->add_option("--trials", opt->trials, "seeded trials")->check(CLI::PositiveNumber);
  c->add_option("--stations", opt->stations, "stations per trial")->check(CLI::Range(3, 100));
  c->add_option("--ga-trials", opt->ga_trials, "trials that also run the GA (slower)")->check(CLI::NonNegativeNumber);
  c->add_flag("--intrinsics-only", opt->intrinsics_only, "only the camera calibration table");
  c->add_option("--checked-trials", opt->checked_trials, "trials that also run the whole default: refinement and held-out check (slower)")
      ->check(CLI::NonNegativeNumber);
  c->add_option("--min-time", opt->min_time_s, "seconds per timing")->check(CLI::PositiveNumber);
  c->callback([opt, &exit_code] {
    run_calib_bench(*opt);
    exit_code = 0;
  });
}

}  // namespace vgrip::bench
