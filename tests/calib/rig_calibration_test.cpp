#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "vgrip/calib/refine.hpp"
#include "vgrip/calib/synth.hpp"
#include "vgrip/geometry/rotation.hpp"

using namespace vgrip;

namespace {
constexpr double kDeg = M_PI / 180.0;
double rot_err_deg(const Transform& a, const Transform& b) { return rotation_distance(a.linear(), b.linear()) / kDeg; }
double trans_err_mm(const Transform& a, const Transform& b) { return (a.translation() - b.translation()).norm() * 1e3; }
std::string tmp(const std::string& name) { return (std::filesystem::temp_directory_path() / ("vgrip_calib_" + name)).string(); }
}  // namespace

TEST_CASE("closed form and least squares meet the accuracy goals on seeded synthetic rigs", "[calib]") {
  double park_deg = 0, park_mm = 0, lsq_deg = 0, lsq_mm = 0;  // sums over the seeds and both cameras
  for (unsigned seed = 1; seed <= 4; ++seed) {
    SynthOptions o;
    o.seed = seed;
    const SynthDataset s = make_synth_dataset(o);
    for (HandEyeMethod m : {HandEyeMethod::Tsai, HandEyeMethod::Park, HandEyeMethod::Daniilidis}) {
      const ClosedFormRig cf = calibrate_closed_form(s.data, m);
      REQUIRE(cf.ok());
      INFO("seed " << seed << " " << to_string(m));
      // Per trial within the goal's 95th percentile (0.4 deg, 4 mm; `vgrip bench calib` measured p95
      // 0.15 deg, 1.3 mm, worst 0.19 deg over 100 trials).
      for (const char* cam : {"C1", "C2"}) {
        const Transform& gt = std::string(cam) == "C1" ? s.X_FC1 : s.X_FC2;
        CHECK(rot_err_deg(cf.calib.X_hand.at(cam), gt) < 0.4);
        CHECK(trans_err_mm(cf.calib.X_hand.at(cam), gt) < 4.0);
      }
    }
    const ClosedFormRig cf = calibrate_closed_form(s.data, HandEyeMethod::Park);
    const LsqResult r = refine_lsq(s.data, cf.calib);
    REQUIRE(r.ok());
    INFO("seed " << seed << " lsq: C1 " << rot_err_deg(r.calib.X_hand.at("C1"), s.X_FC1) << " deg "
                 << trans_err_mm(r.calib.X_hand.at("C1"), s.X_FC1) << " mm");
    for (const char* cam : {"C1", "C2"}) {
      const Transform& gt = std::string(cam) == "C1" ? s.X_FC1 : s.X_FC2;
      CHECK(rot_err_deg(r.calib.X_hand.at(cam), gt) < 0.15);  // `vgrip bench calib`: p95 0.09 deg, 0.34 mm
      CHECK(trans_err_mm(r.calib.X_hand.at(cam), gt) < 0.5);
      park_deg += rot_err_deg(cf.calib.X_hand.at(cam), gt);
      park_mm += trans_err_mm(cf.calib.X_hand.at(cam), gt);
      lsq_deg += rot_err_deg(r.calib.X_hand.at(cam), gt);
      lsq_mm += trans_err_mm(r.calib.X_hand.at(cam), gt);
    }
    CHECK(r.final_rms_px < 0.8);  // 0.5 px noise per axis: about 0.7 px RMS in 2D
    CHECK(r.final_rms_px < r.initial_rms_px);
    CHECK(trans_err_mm(r.calib.X_target, s.X_RT) < 0.5);
  }
  // The refinement beats the closed form it starts from on the whole, not on every draw.
  INFO("mean over 8 frames: park " << park_deg / 8 << " deg " << park_mm / 8 << " mm, lsq " << lsq_deg / 8 << " deg " << lsq_mm / 8 << " mm");
  CHECK(lsq_deg < park_deg);
  CHECK(lsq_mm < 0.5 * park_mm);
}

TEST_CASE("eye-to-hand datasets calibrate X_RC of both fixed cameras, closed form and least squares", "[calib]") {
  SynthOptions o;
  o.eye_to_hand = true;
  o.seed = 5;
  const SynthDataset s = make_synth_dataset(o);
  const ClosedFormRig cf = calibrate_closed_form(s.data, HandEyeMethod::Daniilidis, true);
  REQUIRE(cf.ok());
  const LsqResult r = refine_lsq(s.data, cf.calib);
  REQUIRE(r.ok());
  for (const char* cam : {"C1", "C2"}) {
    INFO(cam);
    CHECK(rot_err_deg(cf.calib.X_hand.at(cam), s.hand(cam)) < 0.6);
    CHECK(trans_err_mm(cf.calib.X_hand.at(cam), s.hand(cam)) < 6.0);
    CHECK(rot_err_deg(r.calib.X_hand.at(cam), s.hand(cam)) < 0.15);
    CHECK(trans_err_mm(r.calib.X_hand.at(cam), s.hand(cam)) < 0.5);
  }
  CHECK(trans_err_mm(r.calib.X_target, s.X_FT) < 0.5);
  const auto rep = stereo_repeatability(s.data, r.calib);  // board corners mapped into the flange frame
  REQUIRE(rep);
  CHECK(rep->rms_mm < 1.0);
}

TEST_CASE("the chapter's GA improves stereo repeatability over perturbed frames, deterministically", "[calib]") {
  SynthOptions o;
  o.seed = 3;
  o.poses = 10;
  const SynthDataset s = make_synth_dataset(o);
  RigCalibration init;
  init.method = "perturbed";
  // Frames off by about 2 mm and 0.2 deg, as the chapter's MCT estimates were.
  init.X_hand["C1"] = s.X_FC1 * make_transform(rotation_from_euler_zyx({0.2 * kDeg, -0.15 * kDeg, 0.1 * kDeg}), Vec3(0.002, -0.0015, 0.001));
  init.X_hand["C2"] = s.X_FC2 * make_transform(rotation_from_euler_zyx({-0.1 * kDeg, 0.2 * kDeg, 0.0}), Vec3(-0.001, 0.002, -0.002));
  init.X_target = s.X_RT;
  int calls = 0;
  GaOptions go;
  go.progress = [&](int, double) { ++calls; };
  const GaResult a = refine_ga(s.data, init, go);
  REQUIRE(a.ok());
  CHECK(calls == 300);
  CHECK(a.bits == 6 * 17 + 6 * 14);  // 10 mm and 1 deg at 1e-4
  CHECK(a.f_final_m < 0.8 * a.f_initial_m);
  // Eq. (19) measures against the first station, noise included: the GA fits that station's noise, so
  // the spread about the mean is not what it improves. vgrip's least squares does better on it.
  const LsqResult l = refine_lsq(s.data, init);
  REQUIRE(l.ok());
  const auto rep_ga = stereo_repeatability(s.data, a.calib), rep_lsq = stereo_repeatability(s.data, l.calib);
  REQUIRE(rep_ga);
  REQUIRE(rep_lsq);
  CHECK(rep_lsq->rms_mm < rep_ga->rms_mm);
  for (double c : a.corrections) CHECK(std::abs(c) <= 5.0);
  const GaResult b = refine_ga(s.data, init, go);
  CHECK(b.f_final_m == a.f_final_m);  // same seed, same answer
}

TEST_CASE("datasets round trip through YAML, and bad ones name the station", "[calib]") {
  SynthOptions o;
  o.poses = 4;
  const SynthDataset s = make_synth_dataset(o);
  const std::string p = tmp("ds.yaml");
  save_calib_dataset(s.data, p);
  const CalibDataset d = load_calib_dataset(p);
  REQUIRE(d.stations.size() == 4);
  CHECK((d.stations[2].X_RF.matrix() - s.data.stations[2].X_RF.matrix()).cwiseAbs().maxCoeff() < 1e-11);
  CHECK((d.stations[1].pixels.at("C2")[5] - s.data.stations[1].pixels.at("C2")[5]).norm() < 1e-9);
  CHECK(d.cameras.at("C1").dist.k1 == Approx(s.data.cameras.at("C1").dist.k1));
  const std::string head = "version: 1\ntarget: {type: chessboard, cols: 2, rows: 2, square: 0.01}\n"
                           "cameras:\n  C1: {width: 640, height: 480, K: [2160, 0, 320, 0, 2160, 240, 0, 0, 1], dist: [0, 0, 0, 0, 0]}\n";
  const std::string ok_pose = "[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]";
  std::ofstream(p) << head << "stations:\n  - X_RF: " << ok_pose << "\n    pixels: {C1: [[1, 2], [3, 4], [5, 6]]}\n";
  CHECK_THROWS_WITH(load_calib_dataset(p), Catch::Contains("station 0") && Catch::Contains("expected 4 corners"));
  std::ofstream(p) << head << "stations:\n  - X_RF: " << ok_pose << "\n  - X_RF: [1,0,0,.nan, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n";
  CHECK_THROWS_WITH(load_calib_dataset(p), Catch::Contains("station 1") && Catch::Contains("not finite"));
  std::ofstream(p) << head << "stations:\n  - kuka: {x: 1200.5, y: -30, z: 850, a: 90, b: 0, c: 180}\n"
                   << "    pixels: {C3: [[1, 2], [3, 4], [5, 6], [7, 8]]}\n";
  CHECK_THROWS_WITH(load_calib_dataset(p), Catch::Contains("unknown camera C3"));
  std::ofstream(p) << head << "stations:\n  - kuka: {x: 1200.5, y: -30, z: 850, a: 90, b: 0, c: 180}\n";
  const CalibDataset k = load_calib_dataset(p);
  CHECK(k.stations[0].X_RF.translation().x() == Approx(1.2005));
  CHECK_THAT(check_dataset(k), Catch::Contains("at least 3 stations"));
  // Every station with one robot pose: named as that, not as weak rotation axes.
  SynthOptions o5;
  o5.poses = 5;
  SynthDataset still = make_synth_dataset(o5);
  for (CalibStation& st : still.data.stations) st.X_RF = still.data.stations[0].X_RF;
  CHECK_THAT(check_dataset(still.data), Catch::Contains("all 5 stations record the same robot pose"));
  still.data.stations[3].X_RF.translation().x() += 0.01;
  CHECK_THAT(check_dataset(still.data), !Catch::Contains("same robot pose") && Catch::Contains("two non-parallel axes"));
  std::remove(p.c_str());
}

TEST_CASE("ViSP's real Franka eye-in-hand data calibrates like ViSP, and the target stays as still", "[calib]") {
  const std::string path = std::string(VGRIP_SHARED_DIR) + "/datasets/visp-franka-eih/dataset.yaml";
  if (!std::filesystem::exists(path)) {
    WARN("dataset not found at " << path);
    return;
  }
  const CalibDataset d = load_calib_dataset(path);  // corners detected in the 8 images
  REQUIRE(d.stations.size() == 8);
  int seen = 0;
  for (const auto& s : d.stations) seen += s.pixels.count("C1") ? 1 : 0;
  CHECK(seen == 8);
  double best_mm = INFINITY, best_deg = INFINITY;
  // ViSP's published eMc: (57.72, -33.92, -42.28) mm, theta-u (0.102, 0.526, 90.629) deg.
  const Transform X_visp = make_transform(rotation_exp(Vec3(0.102, 0.526, 90.629) * kDeg), Vec3(0.05772, -0.03392, -0.04228));
  for (HandEyeMethod m : {HandEyeMethod::Tsai, HandEyeMethod::Park, HandEyeMethod::Daniilidis}) {
    const ClosedFormRig cf = calibrate_closed_form(d, m);
    REQUIRE(cf.ok());
    INFO(to_string(m));
    CHECK(trans_err_mm(cf.calib.X_hand.at("C1"), X_visp) < 2.0);
    CHECK(rot_err_deg(cf.calib.X_hand.at("C1"), X_visp) < 0.3);
    const TargetScatter sc = target_scatter(d, cf.calib, "C1");
    best_mm = std::min(best_mm, sc.rms_mm);
    best_deg = std::min(best_deg, sc.rms_deg);
  }
  CHECK(best_mm < 6.0);  // ViSP reports 5.4 mm / 0.46 deg mean residual on these files
  // The Franka's own pose error dominates here: refinement with robot priors keeps the target as still.
  LsqOptions lo;
  lo.robot_sigma_mm = 2.0;
  lo.robot_sigma_deg = 0.3;
  const LsqResult r = refine_lsq(d, calibrate_closed_form(d, HandEyeMethod::Daniilidis).calib, lo);
  REQUIRE(r.ok());
  const TargetScatter sc = target_scatter(d, r.calib, "C1");
  INFO("lsq scatter " << sc.rms_mm << " mm " << sc.rms_deg << " deg; best closed form " << best_mm << " mm "
                      << best_deg << " deg");
  CHECK(sc.rms_mm <= best_mm * 1.02);
  CHECK(sc.rms_deg <= best_deg * 1.05);
}

TEST_CASE("the stereo pair's bundled station poses are tied by the pair and closer to the truth than each camera's PnP", "[calib]") {
  double mono_deg = 0, stereo_deg = 0, mono_cf = 0, stereo_cf = 0;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    SynthOptions o;
    o.seed = seed;
    const SynthDataset s = make_synth_dataset(o);
    const StationPoses mono = station_target_poses(s.data, TargetPoses::Mono);
    const StationPoses st = station_target_poses(s.data, TargetPoses::Stereo);
    CHECK_FALSE(mono.X_C1C2);
    REQUIRE(st.X_C1C2);
    const Transform X_C1C2 = s.X_FC1.inverse() * s.X_FC2;
    INFO("seed " << seed << ": X_C1C2 off by " << rot_err_deg(*st.X_C1C2, X_C1C2) << " deg " << trans_err_mm(*st.X_C1C2, X_C1C2) << " mm");
    CHECK(rot_err_deg(*st.X_C1C2, X_C1C2) < 0.15);  // seeds 1-4: at most 0.078 deg, 0.69 mm
    CHECK(trans_err_mm(*st.X_C1C2, X_C1C2) < 1.5);
    for (std::size_t k = 0; k < s.data.stations.size(); ++k) {
      const Transform truth = (s.X_RF_true[k] * s.X_FC1).inverse() * s.X_RT;
      REQUIRE(st.X_CT.at("C1")[k]);
      REQUIRE(st.X_CT.at("C2")[k]);
      CHECK(st.X_CT.at("C2")[k]->isApprox(st.X_C1C2->inverse() * *st.X_CT.at("C1")[k], 1e-12));
      mono_deg += rot_err_deg(*mono.X_CT.at("C1")[k], truth);
      stereo_deg += rot_err_deg(*st.X_CT.at("C1")[k], truth);
    }
    const ClosedFormRig a = calibrate_closed_form(s.data, HandEyeMethod::Park, false, TargetPoses::Mono);
    const ClosedFormRig b = calibrate_closed_form(s.data, HandEyeMethod::Park, false, TargetPoses::Stereo);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    mono_cf += rot_err_deg(a.calib.X_hand.at("C1"), s.X_FC1);
    stereo_cf += rot_err_deg(b.calib.X_hand.at("C1"), s.X_FC1);
  }
  INFO("station rotation error, mean over 60: mono " << mono_deg / 60 << " deg, stereo " << stereo_deg / 60 << " deg; Park X_FC1 mean: mono "
                                                      << mono_cf / 4 << ", stereo " << stereo_cf / 4);
  CHECK(stereo_deg < 0.7 * mono_deg);  // bench: median 0.082 against 0.168 deg
  CHECK(stereo_cf < mono_cf);
}

TEST_CASE("one camera: the stereo station poses fall back to its own PnP", "[calib]") {
  SynthOptions o;
  o.baseline = 0;
  const SynthDataset s = make_synth_dataset(o);
  const StationPoses st = station_target_poses(s.data, TargetPoses::Stereo);
  CHECK_FALSE(st.X_C1C2);
  const auto mono = target_poses(s.data, "C1");
  REQUIRE(st.X_CT.at("C1").size() == mono.size());
  for (std::size_t k = 0; k < mono.size(); ++k) CHECK(st.X_CT.at("C1")[k]->isApprox(*mono[k], 1e-12));
}

TEST_CASE("robot priors weigh against the corner noise the residuals show, and reach the goal with a noisy robot", "[calib]") {
  for (unsigned seed : {1u, 2u, 3u, 4u, 7u}) {
    SynthOptions o;
    o.seed = seed;
    o.robot_noise_mm = 0.1;
    o.robot_noise_deg = 0.01;
    const SynthDataset s = make_synth_dataset(o);
    const ClosedFormRig cf = calibrate_closed_form(s.data, HandEyeMethod::Park);
    REQUIRE(cf.ok());
    LsqOptions lo;
    lo.robot_sigma_mm = 0.1;
    lo.robot_sigma_deg = 0.01;
    const LsqResult r = refine_lsq(s.data, cf.calib, lo);
    REQUIRE(r.ok());
    CHECK(r.pixel_sigma == Approx(o.noise_px).epsilon(0.1));  // estimated: the synthetic corners have 0.5 px
    const double deg = rot_err_deg(r.calib.X_hand.at("C1"), s.X_FC1), mm = trans_err_mm(r.calib.X_hand.at("C1"), s.X_FC1);
    INFO("seed " << seed << ": " << deg << " deg " << mm << " mm");
    // Bench over 100 trials: median 0.066, p95 0.18, worst 0.22 deg; 0.37 / 0.74 / 0.92 mm (without the
    // priors: median 0.21 deg, 1.0 mm).
    CHECK(deg < 0.25);
    CHECK(mm < 1.0);
    // Given the noise instead, the same answer.
    lo.pixel_sigma = r.pixel_sigma;
    const LsqResult g = refine_lsq(s.data, cf.calib, lo);
    REQUIRE(g.ok());
    CHECK(rot_err_deg(g.calib.X_hand.at("C1"), r.calib.X_hand.at("C1")) < 1e-3);
  }
}

TEST_CASE("eq. (19) on a rig that cannot triangulate a point counts it as 1 m off, not as the garbage of a failed ray",
          "[calib]") {
  // Two parallel cameras 0.2 m apart; the first point is seen at both principal points: parallel rays.
  PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.intr.fx = cam.intr.fy = 800;
  cam.intr.cx = 320;
  cam.intr.cy = 240;
  StereoViews v;
  v.c1 = v.c2 = cam;
  RigCalibration c;
  c.X_hand["C1"] = Transform::Identity();
  c.X_hand["C2"] = make_transform(Mat3::Identity(), Vec3(0.2, 0, 0));
  for (int k = 0; k < 3; ++k) {
    v.X_RF.push_back(make_transform(Mat3::Identity(), Vec3(0.01 * k, 0, 0)));
    // A point 0.5 m ahead on the first camera's axis (disparity 320 px), then the degenerate one.
    v.pixels.push_back({{Vec2(320 - 800 * 0.01 * k / 0.5, 240), Vec2(320 - 800 * (0.2 + 0.01 * k) / 0.5, 240)},
                        {Vec2(320, 240), Vec2(320, 240)}});
  }
  const double worst = views_worst_repeat_m(v, c);
  CHECK(worst == Approx(1.0));
  // Without the degenerate point the rig measures the other one exactly.
  for (auto& p : v.pixels) p.pop_back();
  CHECK(views_worst_repeat_m(v, c) < 1e-9);
}
