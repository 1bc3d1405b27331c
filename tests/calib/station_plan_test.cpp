#include <yaml-cpp/yaml.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>

#include <random>

#include "vgrip/calib/intrinsics.hpp"
#include "vgrip/calib/refine.hpp"
#include "vgrip/calib/station_plan.hpp"
#include "vgrip/calib/synth.hpp"
#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/rotation.hpp"

using namespace vgrip;

namespace {
constexpr double kDeg = M_PI / 180.0;
double rot_err_deg(const Transform& a, const Transform& b) { return rotation_distance(a.linear(), b.linear()) / kDeg; }

std::map<std::string, Transform> pair_in_c1(const SynthDataset& s) {
  return {{"C1", Transform::Identity()}, {"C2", s.X_FC1.inverse() * s.X_FC2}};
}
}  // namespace

TEST_CASE("a station plan sees the whole board in both cameras and goes to the tilt limit all around", "[calib]") {
  const SynthDataset s = make_synth_dataset(SynthOptions{});
  const StationPlanOptions po;
  const std::vector<Transform> views = plan_board_views(s.data.target, s.data.cameras, pair_in_c1(s), po);
  REQUIRE(views.size() == 15);
  const Vec3 centre(3.5 * 0.012, 2.5 * 0.012, 0);
  int at_limit = 0;
  Vec2 mean_dir = Vec2::Zero();
  std::vector<Transform> X_RF;
  for (const Transform& X_C1T : views) {
    for (const auto& [name, cam] : s.data.cameras)
      for (const Vec3& p : s.data.target.corners()) {
        const auto u = cam.project(pair_in_c1(s).at(name).inverse() * X_C1T * p);
        REQUIRE(u);
        CHECK(cam.in_image(*u, 2.0));
      }
    const Transform X_TC = X_C1T.inverse();
    // Camera 1 looks at the board's centre from 0.45 m +- 8 %, at most 30 deg off the board's normal.
    const Vec3 to_centre = centre - X_TC.translation();
    CHECK(to_centre.normalized().dot(X_TC.linear().col(2)) == Approx(1.0).margin(1e-12));
    CHECK(to_centre.norm() >= 0.45 * 0.92 - 1e-9);
    CHECK(to_centre.norm() <= 0.45 * 1.08 + 1e-9);
    const double tilt = std::acos(X_TC.linear().col(2).z()) / kDeg;
    CHECK(tilt <= 30 + 1e-9);
    if (tilt > 30 - 1e-6) ++at_limit;
    mean_dir += X_TC.translation().head<2>() - centre.head<2>();
    X_RF.push_back(s.X_RT * X_TC * s.X_FC1.inverse());
  }
  CHECK(at_limit >= 4);  // measured: 5 of 15 at 30 deg; the rest pulled in to keep the board in both views
  CHECK(mean_dir.norm() / 15 < 0.05);  // the views surround the board (each is 0.2 m off its normal)
  const StationDiversity div = station_diversity(X_RF);
  CHECK(div.adequate);
  CHECK(div.axis_strength_deg.minCoeff() > 10);
}

TEST_CASE("planned stations calibrate the rig as well as stations drawn at random inside the same limits", "[calib]") {
  double lsq_random = 0, lsq_planned = 0, lsq_planned_worst = 0, mm_planned_worst = 0;
  const int seeds = 20;
  for (unsigned seed = 1; seed <= seeds; ++seed) {
    for (bool planned : {false, true}) {
      SynthOptions o;
      o.seed = seed;
      o.planned = planned;
      const SynthDataset s = make_synth_dataset(o);
      const ClosedFormRig cf = calibrate_closed_form(s.data, HandEyeMethod::Park);
      REQUIRE(cf.ok());
      LsqOptions exact;  // the synthetic robot is exact: no noise to estimate (that is calibrate_test's)
      exact.estimate_robot_noise = false;
      const LsqResult l = refine_lsq(s.data, cf.calib, exact);
      REQUIRE(l.ok());
      for (const char* cam : {"C1", "C2"}) {
        const Transform& gt = std::string(cam) == "C1" ? s.X_FC1 : s.X_FC2;
        (planned ? lsq_planned : lsq_random) += rot_err_deg(l.calib.X_hand.at(cam), gt) / (2 * seeds);
        if (!planned) continue;
        lsq_planned_worst = std::max(lsq_planned_worst, rot_err_deg(l.calib.X_hand.at(cam), gt));
        mm_planned_worst = std::max(mm_planned_worst, (l.calib.X_hand.at(cam).translation() - gt.translation()).norm() * 1e3);
      }
    }
  }
  INFO("lsq over " << seeds << " seeds: mean rotation error random " << lsq_random << " deg, planned " << lsq_planned
                   << " deg; planned worst " << lsq_planned_worst << " deg " << mm_planned_worst << " mm");
  CHECK(lsq_planned < 1.15 * lsq_random);  // measured 1.03x
  CHECK(lsq_planned_worst < 0.15);          // measured 0.108 deg
  CHECK(mm_planned_worst < 0.6);
}

TEST_CASE("a plan names the station and camera that cannot see the board, and refuses bad options", "[calib]") {
  const SynthDataset s = make_synth_dataset(SynthOptions{});
  ChessboardTarget big = s.data.target;
  big.square = 0.04;  // 0.28 m wide: more than the view at 0.45 m
  try {
    plan_board_views(big, s.data.cameras, pair_in_c1(s), StationPlanOptions{});
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find("station 1: camera C") != std::string::npos);
  }
  StationPlanOptions bad;
  bad.max_tilt_deg = NAN;
  CHECK_THROWS_AS(plan_board_views(s.data.target, s.data.cameras, pair_in_c1(s), bad), std::invalid_argument);
  bad = StationPlanOptions{};
  bad.stations = 0;
  CHECK_THROWS_AS(plan_board_views(s.data.target, s.data.cameras, pair_in_c1(s), bad), std::invalid_argument);
  CHECK_THROWS_AS(plan_board_views(s.data.target, s.data.cameras, {{"C1", Transform::Identity()}}, StationPlanOptions{}),
                  std::invalid_argument);  // no pose for C2
}

TEST_CASE("a plan file holds the KUKA frames to jog to and the images to record, in the dataset format", "[calib]") {
  SynthOptions o;
  o.planned = true;
  const SynthDataset s = make_synth_dataset(o);
  const std::string dir = (std::filesystem::temp_directory_path() / "vgrip_calib_plan").string();
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/plan.yaml";
  save_calib_plan(s.data, path);
  const YAML::Node n = YAML::LoadFile(path);
  REQUIRE(n["stations"].size() == 15);
  for (std::size_t i = 0; i < 15; ++i) {
    const YAML::Node k = n["stations"][i]["kuka"];
    const Transform X = transform_from_kuka({k["x"].as<double>(), k["y"].as<double>(), k["z"].as<double>(), k["a"].as<double>(),
                                             k["b"].as<double>(), k["c"].as<double>()});
    CHECK((X.translation() - s.data.stations[i].X_RF.translation()).norm() < 1e-8);
    CHECK(rotation_distance(X.linear(), s.data.stations[i].X_RF.linear()) < 1e-8);
  }
  CHECK(n["stations"][0]["images"]["C1"].as<std::string>() == "images/c1_001.png");
  CHECK(n["stations"][14]["images"]["C2"].as<std::string>() == "images/c2_015.png");
  // The dataset reader takes it as a dataset: it goes on to the images, which are not recorded yet.
  try {
    load_calib_dataset(path);
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find("c1_001.png") != std::string::npos);
  }
}

TEST_CASE("eye-to-hand: the plan carries the board to each view of the fixed cameras, and the rig calibrates from it", "[calib]") {
  SynthOptions o;
  o.eye_to_hand = true;
  o.planned = true;
  const SynthDataset s = make_synth_dataset(o);
  REQUIRE(s.data.stations.size() == 15);
  const std::vector<Transform> views =
      plan_board_views(s.data.target, s.data.cameras, {{"C1", Transform::Identity()}, {"C2", s.X_RC1.inverse() * s.X_RC2}}, {});
  for (std::size_t i = 0; i < views.size(); ++i) {
    CHECK(s.data.stations[i].pixels.size() == 2);  // both cameras saw every corner
    const Transform X_C1T = s.X_RC1.inverse() * s.data.stations[i].X_RF * s.X_FT;
    CHECK((X_C1T.translation() - views[i].translation()).norm() < 1e-12);
    CHECK(rotation_distance(X_C1T.linear(), views[i].linear()) < 1e-12);
  }
  const ClosedFormRig cf = calibrate_closed_form(s.data, HandEyeMethod::Park, true);
  REQUIRE(cf.ok());
  const LsqResult l = refine_lsq(s.data, cf.calib);
  REQUIRE(l.ok());
  CHECK(rot_err_deg(l.calib.X_hand.at("C1"), s.X_RC1) < 0.1);
  CHECK((l.calib.X_hand.at("C1").translation() - s.X_RC1.translation()).norm() < 0.5e-3);
}

TEST_CASE("an intrinsics plan puts the board at the image's corners, tilts it about both axes, and calibrates the camera",
          "[calib]") {
  PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.intr = {610.0, 604.0, 0.0, 322.5, 236.0};
  cam.dist = {-0.21, 0.08, 0.0012, -0.0008, -0.01};
  const ChessboardTarget board{9, 6, 0.025};
  IntrinsicsPlanOptions o;
  const std::vector<Transform> views = plan_intrinsic_views(board, cam, o);
  REQUIRE(views.size() == 15);
  int near_corner = 0;
  double max_about_x = 0, max_about_y = 0;
  for (const Transform& X : views) {
    for (const Vec3& p : board.corners()) {
      const auto u = cam.project(X * p);
      REQUIRE(u);
      CHECK(cam.in_image(*u, 2.0));
    }
    const Vec3 centre(0.5 * (board.cols - 1) * board.square, 0.5 * (board.rows - 1) * board.square, 0);
    const Vec2 c = *cam.project(X * centre);
    near_corner += std::abs(c.x() - 320) > 100 && std::abs(c.y() - 240) > 70;
    // The board's normal seen from the camera's line of sight to it: tilt about the board's x and y.
    const Vec3 n = X.linear().transpose() * (X * centre).normalized();  // line of sight in the board frame
    max_about_x = std::max(max_about_x, std::abs(std::atan2(n.y(), n.z())));  // the board's z points away from the camera
    max_about_y = std::max(max_about_y, std::abs(std::atan2(n.x(), n.z())));
  }
  INFO(near_corner << " views near a corner; tilt about x " << max_about_x / kDeg << " deg, about y " << max_about_y / kDeg);
  CHECK(near_corner >= 4);
  CHECK(max_about_x > 30 * kDeg);
  CHECK(max_about_y > 30 * kDeg);
  // Calibrated from the plan's views with 0.5 px noise: better than from as many random views at the
  // same distance and tilt limit (their centres in the middle 60 % of the image).
  const ChessboardTarget& b = board;
  double planned = 0, random = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0, 0.5);
    std::vector<std::vector<Vec2>> px;
    for (const Transform& X : views) {
      px.emplace_back();
      for (const Vec3& p : b.corners()) px.back().push_back(*cam.project(X * p) + Vec2(g(rng), g(rng)));
    }
    const IntrinsicsResult rp = calibrate_intrinsics(b, 640, 480, px);
    SynthViewsOptions so;
    so.seed = seed;
    so.distance = cam.intr.fx * (board.cols + 1) * board.square / (o.fill * cam.width);  // the plan's distance
    so.max_tilt_deg = o.max_tilt_deg;
    const IntrinsicsResult rr = calibrate_intrinsics(b, 640, 480, make_synth_views(cam, b, so).pixels);
    REQUIRE(rp.ok());
    REQUIRE(rr.ok());
    planned += std::abs(rp.camera.intr.fx - cam.intr.fx) + std::hypot(rp.camera.intr.cx - cam.intr.cx, rp.camera.intr.cy - cam.intr.cy);
    random += std::abs(rr.camera.intr.fx - cam.intr.fx) + std::hypot(rr.camera.intr.cx - cam.intr.cx, rr.camera.intr.cy - cam.intr.cy);
  }
  INFO("focal + principal point error summed over 10 seeds: planned " << planned << " px, random " << random << " px");
  CHECK(planned < 0.8 * random);  // measured 52.0 against 80.7 px
  IntrinsicsPlanOptions bad;
  bad.fill = 1.5;
  CHECK_THROWS_AS(plan_intrinsic_views(board, cam, bad), std::invalid_argument);
}
