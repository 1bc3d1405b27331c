#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include "vgrip/calib/calibrate.hpp"
#include "vgrip/calib/synth.hpp"
#include "vgrip/geometry/rotation.hpp"

using namespace vgrip;

namespace {
constexpr double kDeg = M_PI / 180.0;
double rot_err_deg(const Transform& a, const Transform& b) { return rotation_distance(a.linear(), b.linear()) / kDeg; }
double trans_err_mm(const Transform& a, const Transform& b) { return (a.translation() - b.translation()).norm() * 1e3; }
}  // namespace

TEST_CASE("variance components: the robot's pose noise and the corners' are estimated from the data", "[calib]") {
  for (unsigned seed : {1u, 2u}) {  // seeds 3 and 4 gave 0.481 / 0.477 px, 0.509 / 0.440 mm, 0.034 / 0.045 deg
    SynthOptions o;
    o.seed = seed;
    o.robot_noise_mm = 0.5;
    o.robot_noise_deg = 0.05;
    const SynthDataset s = make_synth_dataset(o);
    const ClosedFormRig cf = calibrate_closed_form(s.data, HandEyeMethod::Park);
    REQUIRE(cf.ok());
    const LsqResult r = refine_lsq(s.data, cf.calib);  // the defaults: every noise estimated
    REQUIRE(r.ok());
    INFO("seed " << seed << ": " << r.pixel_sigma << " px, " << r.robot_sigma_mm << " mm, " << r.robot_sigma_deg << " deg in "
                 << r.noise_rounds << " rounds");
    CHECK(r.noise_rounds < LsqOptions{}.max_noise_rounds);
    CHECK(r.pixel_sigma == Approx(o.noise_px).epsilon(0.1));
    CHECK(r.robot_sigma_mm == Approx(o.robot_noise_mm).epsilon(0.25));
    CHECK(r.robot_sigma_deg == Approx(o.robot_noise_deg).epsilon(0.5));
    // As good as priors given the true noise, and much better than trusting the robot.
    LsqOptions truth;
    truth.robot_sigma_mm = o.robot_noise_mm;
    truth.robot_sigma_deg = o.robot_noise_deg;
    const LsqResult t = refine_lsq(s.data, cf.calib, truth);
    LsqOptions as_recorded;
    as_recorded.estimate_robot_noise = false;
    const LsqResult a = refine_lsq(s.data, cf.calib, as_recorded);
    REQUIRE(t.ok());
    REQUIRE(a.ok());
    const double e = rot_err_deg(r.calib.X_hand.at("C1"), s.X_FC1), et = rot_err_deg(t.calib.X_hand.at("C1"), s.X_FC1);
    const double m = trans_err_mm(r.calib.X_hand.at("C1"), s.X_FC1), mt = trans_err_mm(t.calib.X_hand.at("C1"), s.X_FC1);
    INFO("X_FC1 error: estimated " << e << " deg " << m << " mm, true priors " << et << " deg " << mt << " mm, as recorded "
                                   << rot_err_deg(a.calib.X_hand.at("C1"), s.X_FC1) << " deg "
                                   << trans_err_mm(a.calib.X_hand.at("C1"), s.X_FC1) << " mm");
    CHECK(e < et + 0.02);
    CHECK(m < mt + 0.2);
    CHECK(a.pixel_sigma == 0);
  }
}

TEST_CASE("an exact robot's estimated noise sinks to its floor, and the answer is the one without corrections", "[calib]") {
  SynthOptions o;
  o.seed = 3;
  const SynthDataset s = make_synth_dataset(o);
  const ClosedFormRig cf = calibrate_closed_form(s.data, HandEyeMethod::Park);
  REQUIRE(cf.ok());
  const LsqOptions defaults;
  const LsqResult r = refine_lsq(s.data, cf.calib);
  LsqOptions as_recorded;
  as_recorded.estimate_robot_noise = false;
  const LsqResult a = refine_lsq(s.data, cf.calib, as_recorded);
  REQUIRE(r.ok());
  REQUIRE(a.ok());
  INFO(r.robot_sigma_mm << " mm " << r.robot_sigma_deg << " deg");
  CHECK(r.robot_sigma_mm < 2 * defaults.robot_sigma_floor_mm);
  CHECK(r.robot_sigma_deg < 2 * defaults.robot_sigma_floor_deg);
  CHECK(r.pixel_sigma == Approx(o.noise_px).epsilon(0.1));
  for (const char* cam : {"C1", "C2"}) {
    CHECK(rot_err_deg(r.calib.X_hand.at(cam), a.calib.X_hand.at(cam)) < 0.005);
    CHECK(trans_err_mm(r.calib.X_hand.at(cam), a.calib.X_hand.at(cam)) < 0.05);
  }
}

TEST_CASE("held-out evidence: the truth predicts each left-out station to the corner noise, a failing calibrator to nothing",
          "[calib]") {
  SynthOptions o;
  o.seed = 2;
  o.poses = 6;
  const SynthDataset s = make_synth_dataset(o);
  RigCalibration truth;
  truth.X_hand = {{"C1", s.X_FC1}, {"C2", s.X_FC2}};
  truth.X_target = s.X_RT;
  int calls = 0;
  const HeldOutEvidence e = held_out_evidence(s.data, truth, [&](const CalibDataset& dk) -> std::optional<RigCalibration> {
    ++calls;
    CHECK(dk.stations.size() == s.data.stations.size() - 1);
    return truth;
  });
  CHECK(calls == 6);
  CHECK(e.stations == 6);
  CHECK(e.loso_rms_px == Approx(o.noise_px * std::sqrt(2.0)).epsilon(0.15));  // 2 axes of 0.5 px
  CHECK(e.scatter_mm < 0.5);
  const HeldOutEvidence none = held_out_evidence(s.data, truth, [](const CalibDataset&) { return std::nullopt; });
  CHECK(none.stations == 0);
  CHECK(std::isinf(none.loso_rms_px));
  const CalibDataset d2 = without_station(s.data, 2);
  REQUIRE(d2.stations.size() == 5);
  CHECK(d2.stations[2].X_RF.isApprox(s.data.stations[3].X_RF));
}

TEST_CASE("calibrate_rig with its defaults keeps the refinement where it is better and meets the synthetic goals",
          "[calib][scenario]") {
  for (unsigned seed : {1u, 4u}) {
    SynthOptions o;
    o.seed = seed;
    const SynthDataset s = make_synth_dataset(o);
    const RigResult r = calibrate_rig(s.data);
    REQUIRE(r.ok());
    INFO("seed " << seed << ": " << r.verdict);
    CHECK(r.refinement_kept);
    REQUIRE(r.lsq);
    REQUIRE(r.closed_evidence);
    REQUIRE(r.refined_evidence);
    CHECK(r.refined_evidence->stations == 15);
    CHECK(r.refined_evidence->loso_rms_px < r.closed_evidence->loso_rms_px);
    CHECK(r.calib.method == std::string(to_string(r.best_method)) + "+lsq");
    for (const char* cam : {"C1", "C2"}) {
      const Transform& gt = std::string(cam) == "C1" ? s.X_FC1 : s.X_FC2;
      CHECK(rot_err_deg(r.calib.X_hand.at(cam), gt) < 0.15);  // as refine_lsq alone (rig_calibration_test)
      CHECK(trans_err_mm(r.calib.X_hand.at(cam), gt) < 0.5);
    }
  }
}

TEST_CASE("ViSP's real Franka set with the defaults: near ViSP's eMc, and a refinement that trusts the robot is refused",
          "[calib]") {
  const std::string path = std::string(VGRIP_SHARED_DIR) + "/datasets/visp-franka-eih/dataset.yaml";
  if (!std::filesystem::exists(path)) {
    WARN("SKIPPED: the Franka dataset is not at " << path);
    return;
  }
  const CalibDataset d = load_calib_dataset(path);
  // ViSP's published eMc: (57.72, -33.92, -42.28) mm, theta-u (0.102, 0.526, 90.629) deg.
  const Transform X_visp = make_transform(rotation_exp(Vec3(0.102, 0.526, 90.629) * kDeg), Vec3(0.05772, -0.03392, -0.04228));
  std::vector<std::string> lines;
  RigOptions o;
  o.progress = [&](const std::string& l) { lines.push_back(l); };
  const RigResult r = calibrate_rig(d, o);
  REQUIRE(r.ok());
  INFO(r.verdict);
  CHECK(lines.size() == 16);  // 8 stations held out, closed form and refined
  const Transform& X = r.calib.X_hand.at("C1");
  CHECK(trans_err_mm(X, X_visp) < 3.0);
  CHECK(rot_err_deg(X, X_visp) < 0.3);
  double best_mm = INFINITY, best_deg = INFINITY;
  for (const auto& [m, cf] : r.closed_forms) {
    const TargetScatter sc = target_scatter(d, cf.calib, "C1");
    best_mm = std::min(best_mm, sc.rms_mm);
    best_deg = std::min(best_deg, sc.rms_deg);
  }
  const TargetScatter sc = target_scatter(d, r.calib, "C1");
  INFO("scatter " << sc.rms_mm << " mm " << sc.rms_deg << " deg; best closed form " << best_mm << " mm " << best_deg << " deg");
  CHECK(sc.rms_mm <= 1.05 * best_mm);
  CHECK(sc.rms_deg <= 1.05 * best_deg);
  REQUIRE(r.lsq);
  INFO("estimated noise: " << r.lsq->pixel_sigma << " px, " << r.lsq->robot_sigma_mm << " mm, " << r.lsq->robot_sigma_deg << " deg");
  CHECK(r.lsq->robot_sigma_mm > 1.0);  // a Franka repeats its absolute pose to millimetres, not to the corners' 0.35 px
  CHECK(r.lsq->robot_sigma_deg > 0.1);
  CHECK(r.lsq->pixel_sigma < 1.0);

  // The refinement that trusts the recorded poses: 1.55 deg of target scatter against 0.40 for the
  // closed form, unchecked. The check sees it and keeps the closed form.
  RigOptions trusting;
  trusting.lsq.estimate_robot_noise = false;
  trusting.check = false;
  const RigResult bad = calibrate_rig(d, trusting);
  REQUIRE(bad.ok());
  CHECK(bad.refinement_kept);
  CHECK(target_scatter(d, bad.calib, "C1").rms_deg > 3 * best_deg);
  trusting.check = true;
  const RigResult checked = calibrate_rig(d, trusting);
  REQUIRE(checked.ok());
  INFO(checked.verdict);
  CHECK_FALSE(checked.refinement_kept);
  CHECK(checked.verdict.find("kept the closed form") == 0);
  CHECK(checked.verdict.find("target scatter is worse") != std::string::npos);  // 1.55 against 0.40 deg
  CHECK(checked.calib.method == to_string(checked.best_method));
  CHECK(target_scatter(d, checked.calib, "C1").rms_deg <= 1.05 * best_deg);
}
