#include <catch2/catch.hpp>

#include <random>

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/verify/experiment.hpp"

using namespace vgrip;

namespace {
PoseKuka pose(double x, double y, double z, double a, double b, double c) { return {{x, y, z, a, b, c}}; }
}  // namespace

TEST_CASE("ISO 9283: RP and AP on hand-made poses", "[verify]") {
  // Four positions 1 mm from their barycentre (the origin): l = 1 each, s = 0, RP = 1 mm.
  // A: 10, 12, 8, 10 deg: mean 10, s = sqrt(8 / 3), RP_A = 3 s; B about +-180 deg (wrapped); C fixed.
  const std::vector<PoseKuka> m{pose(1, 0, 0, 10, 179, 5), pose(-1, 0, 0, 12, -179, 5), pose(0, 1, 0, 8, 179, 5),
                                pose(0, -1, 0, 10, -179, 5)};
  const Iso9283 r = iso9283(m, pose(0, 0, 2, 9, -180, 5));
  CHECK(r.rp_mm == Approx(1.0).margin(1e-12));
  CHECK(r.ap_mm == Approx(2.0).margin(1e-12));
  CHECK(r.rp_deg[0] == Approx(3 * std::sqrt(8.0 / 3.0)).margin(1e-12));
  CHECK(r.ap_deg[0] == Approx(1.0).margin(1e-12));
  CHECK(r.rp_deg[1] == Approx(3 * std::sqrt(4.0 / 3.0)).margin(1e-9));  // 179, 181, 179, 181 about 180
  CHECK(r.ap_deg[1] == Approx(0.0).margin(1e-9));
  CHECK(r.rp_deg[2] == Approx(0.0).margin(1e-12));
  CHECK(r.rp_deg_max() == Approx(r.rp_deg[0]));
  const Iso9283 q = iso9283({pose(1, 0, 0, 0, 0, 0), pose(-3, 0, 0, 0, 0, 0), pose(2, 0, 0, 0, 0, 0), pose(0, 0, 0, 0, 0, 0)},
                            pose(0, 0, 0, 0, 0, 0));
  // Distances 1, 3, 2, 0 from the barycentre (the origin): l-bar = 1.5, s = sqrt(5 / 3).
  CHECK(q.rp_mm == Approx(1.5 + 3 * std::sqrt(5.0 / 3.0)).margin(1e-12));
}

TEST_CASE("object pose from 3 points: eq. (16) frame and NLSF recover the pose, and NLSF fits the points better", "[verify]") {
  const std::array<Vec3, 3> f = experiment_features_O(0.12);
  const KukaFrame truth{1200.5, -30.2, 25.0, 33.0, 4.0, -7.0};
  const Transform X = transform_from_kuka(truth);
  std::array<Vec3, 3> P;
  for (int i = 0; i < 3; ++i) P[i] = X * f[i];
  const ObjectPose exact = object_pose_from_points(P, f);
  REQUIRE(exact.ok());
  const double t[6] = {truth.x_mm, truth.y_mm, truth.z_mm, truth.a_deg, truth.b_deg, truth.c_deg};
  for (int c = 0; c < 6; ++c) {
    CHECK(exact.eq16.v[c] == Approx(t[c]).margin(1e-9));
    CHECK(exact.nlsf.v[c] == Approx(t[c]).margin(1e-7));
  }
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 3e-4);
  for (Vec3& p : P) p += Vec3(n(rng), n(rng), n(rng));
  const ObjectPose noisy = object_pose_from_points(P, f);
  REQUIRE(noisy.ok());
  const auto sse = [&](const PoseKuka& q) {
    const Transform Y = transform_from_kuka({q.v[0], q.v[1], q.v[2], q.v[3], q.v[4], q.v[5]});
    double s = 0;
    for (int i = 0; i < 3; ++i) s += (Y * f[i] - P[i]).squaredNorm();
    return s;
  };
  CHECK(sse(noisy.nlsf) < sse(noisy.eq16));
  // Collinear points span no frame.
  CHECK_FALSE(object_pose_from_points({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)}, f).ok());
}

TEST_CASE("the experiment, reduced: one baseline, one object position, 4 vantage points", "[verify]") {
  ExperimentOptions o;
  o.baselines = {0.22};
  o.object_positions = 1;
  o.vantage_points = 4;
  o.ga_generations = 100;
  o.seed = 2;
  const ExperimentResult r = run_experiment(o);
  REQUIRE(r.baselines.size() == 1);
  const BaselineResult& b = r.baselines[0];
  REQUIRE(b.ops.size() == 1);
  REQUIRE(b.ops[0].vps.size() == 4);
  for (const VantageMeasurement& m : b.ops[0].vps) {
    CHECK(m.distance_mm >= 250);
    CHECK(m.distance_mm <= 600);
    for (const ObjectPose& p : m.pose) CHECK(p.ok());
  }
  const int v1 = static_cast<int>(Variant::DistortionCorrected), v3 = static_cast<int>(Variant::DistortionUncorrected);
  const int vg = static_cast<int>(Variant::Vgrip), tv = static_cast<int>(Variant::TrueVgrip);
  // The GA improves its own criterion, eq. (19), on the data it was given.
  CHECK(b.ga_f_final_mm < b.ga_f_initial_mm);
  // Variant (3), without the corrections, repeats worse than (1) on that data.
  CHECK(b.worst_repeat_mm[v3] + b.worst_repeat_deg[v3] > b.worst_repeat_mm[v1] + b.worst_repeat_deg[v1]);
  // vgrip is the best of the calibrated variants: closest to the true hand-eye, most accurate, most
  // repeatable ...
  for (int v : {v1, static_cast<int>(Variant::NoDistortionCorrected), v3}) {
    CHECK(b.hand_eye_err_mm[vg][0] < b.hand_eye_err_mm[v][0]);
    CHECK(b.worst_ap_mm[vg] < b.worst_ap_mm[v]);
    CHECK(b.worst_rp_mm[vg] < b.worst_rp_mm[v]);
    CHECK(b.worst_rp_deg[vg] < b.worst_rp_deg[v]);
  }
  // ... and near what the true calibration gives on the same pixels (4 vantage points only: 25 %;
  // the full run's goal is 10 %).
  CHECK(b.worst_rp_mm[vg] <= 1.25 * b.worst_rp_mm[tv]);
  CHECK(b.worst_rp_deg[vg] <= 1.25 * b.worst_rp_deg[tv]);
}

TEST_CASE("the experiment refuses options it cannot run", "[verify]") {
  ExperimentOptions o;
  o.vantage_points = 1;
  CHECK_THROWS_AS(run_experiment(o), std::invalid_argument);
  o = ExperimentOptions{};
  o.baselines = {2.0};
  CHECK_THROWS_AS(run_experiment(o), std::invalid_argument);
}

TEST_CASE("the experiment with rendered images: tag centres through the detector measure the pose", "[verify][scenario]") {
  ExperimentOptions o;
  o.baselines = {0.33};
  o.object_positions = 1;
  o.vantage_points = 3;
  o.ga_generations = 20;
  o.images = true;
  o.feature_size = 0.06;
  const ExperimentResult r = run_experiment(o);
  const BaselineResult& b = r.baselines.at(0);
  REQUIRE(b.ops.at(0).vps.size() == 3);
  // With the true calibration, what is left is the detector's corner error: well under the chapter's +-1 mm / +-1 deg.
  const int tv = static_cast<int>(Variant::TrueVgrip);
  CHECK(b.worst_repeat_mm[tv] < 0.3);
  CHECK(b.worst_repeat_deg[tv] < 0.3);
  CHECK(b.worst_ap_mm[tv] < 0.3);
  // The calibration's corners came from rendered chessboards through the detector: its residual is the
  // detector's, not the 0.5 px per axis (0.7 px RMS) of the camera-model runs, and
  // the refinement calibrates from them (measured 0.30 px, 0.034 mm, 0.006 deg).
  CHECK(b.lsq_rms_px < 0.5);
  const int vg = static_cast<int>(Variant::Vgrip);
  CHECK(b.hand_eye_err_mm[vg][0] < 0.15);
  CHECK(b.hand_eye_err_deg[vg][0] < 0.05);
  // The features are the tag centres on the object's top face: the triangle of the camera-model runs.
  for (int i = 0; i < 3; ++i) CHECK((r.features_O[i] - experiment_features_O(0.06)[i]).norm() < 1e-12);
}
