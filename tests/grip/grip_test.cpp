#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "support/random.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/grip/grip.hpp"

using namespace vgrip;
using vgrip::test::max_abs_diff;
using vgrip::test::random_transform;

namespace {

// A cell like the chapter's Fig. 8-9: robot base R, flange F with camera C1 and gripper G, object W.
struct Cell {
  Transform X_FC1, X_FG, X_RF_look, X_RW, X_WGb, X_GbGa;
  std::vector<Vec3> p_W;  // object features
};

Cell make_cell(std::mt19937& rng) {
  Cell c;
  c.X_FC1 = make_transform(rotation_from_euler_zyx({0.05, -0.1, 0.02}), Vec3(0.08, -0.11, 0.06));
  c.X_FG = make_transform(rotation_from_euler_zyx({0.0, 0.0, 0.0}), Vec3(0.0, 0.0, 0.18));
  c.X_RF_look = make_transform(rotation_from_euler_zyx({0.2, M_PI - 0.1, 0.05}), Vec3(1.2, -0.03, 0.85));
  // Object 0.4 m in front of camera 1 at Look.
  const Transform X_RC1 = c.X_RF_look * c.X_FC1;
  c.X_RW = X_RC1 * make_transform(rotation_from_euler_zyx({0.3, 0.1, -0.2}), Vec3(0.01, 0.02, 0.4));
  // Before-grip 0.1 m above the object's grip point, after-grip at it.
  c.X_WGb = make_transform(rotation_from_euler_zyx({0.0, M_PI, 0.0}), Vec3(0.02, 0.0, 0.1));
  c.X_GbGa = make_transform(Mat3::Identity(), Vec3(0.0, 0.0, 0.1));
  std::uniform_real_distribution<double> u(-0.04, 0.04);
  for (int i = 0; i < 6; ++i) c.p_W.emplace_back(u(rng), u(rng), 0.5 * u(rng));
  return c;
}

TaughtGrip teach(const Cell& c) {
  const Transform X_RGb = c.X_RW * c.X_WGb;
  TaughtGrip t = TaughtGrip::from_robot_poses(c.X_FC1, c.X_FG, c.X_RF_look, X_RGb, X_RGb * c.X_GbGa);
  const Transform X_C1W = (c.X_RF_look * c.X_FC1).inverse() * c.X_RW;
  t.X_C1W = X_C1W;
  for (const Vec3& p : c.p_W) t.p_C1.push_back(X_C1W * p);
  return t;
}

}  // namespace

TEST_CASE("(15a) and (15b) put the gripper on a moved part to 1e-9", "[grip]") {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const Cell c = make_cell(rng);
    const TaughtGrip taught = teach(c);
    // The part moves by a known X (in the base frame) and the robot stands somewhere else (position N).
    Transform move = random_transform(rng, 0.1);
    move.linear() = rotation_exp(rotation_log(move.linear()) * 0.3);
    const Transform X_RW_now = move * c.X_RW;
    const Transform X_RF_now = c.X_RF_look * random_transform(rng, 0.05);
    const Transform X_RGp = X_RF_now * c.X_FG;
    const Transform X_RC1p = X_RF_now * c.X_FC1;
    // What the cameras measure at N.
    const Transform X_C1pW = X_RC1p.inverse() * X_RW_now;
    std::vector<Vec3> p_C1p;
    for (const Vec3& p : c.p_W) p_C1p.push_back(X_C1pW * p);

    const Transform want_Gb = X_RW_now * c.X_WGb;
    const Transform want_Ga = want_Gb * c.X_GbGa;
    const GripTargets a = grip_exterior(taught, X_C1pW, X_RGp);
    CHECK(max_abs_diff(a.X_RGb, want_Gb) < 1e-9);
    CHECK(max_abs_diff(a.X_RGa, want_Ga) < 1e-9);
    for (AbsoluteOrientationMethod m :
         {AbsoluteOrientationMethod::Horn, AbsoluteOrientationMethod::Svd, AbsoluteOrientationMethod::ThreePoint}) {
      AbsoluteOrientationOptions o;
      o.method = m;
      const RelativeGrip b = grip_relative(taught, p_C1p, X_RGp, o);
      REQUIRE(b.ok());
      CHECK(max_abs_diff(b.targets.X_RGb, want_Gb) < 1e-9);
      CHECK(max_abs_diff(b.targets.X_RGa, want_Ga) < 1e-9);
      // Both methods agree on the same scene.
      CHECK(max_abs_diff(b.targets.X_GpGb, a.X_GpGb) < 1e-9);
    }
  }
}

TEST_CASE("at the Look position with the part where it was taught, X_GpGb is the taught X_GGb", "[grip]") {
  std::mt19937 rng(2);
  const Cell c = make_cell(rng);
  const TaughtGrip taught = teach(c);
  const GripTargets a = grip_exterior(taught, taught.X_C1W, c.X_RF_look * c.X_FG);
  CHECK(max_abs_diff(a.X_GpGb, taught.X_GGb) < 1e-12);
  const RelativeGrip b = grip_relative(taught, taught.p_C1, c.X_RF_look * c.X_FG);
  REQUIRE(b.ok());
  CHECK(max_abs_diff(b.camera_motion.X, Transform::Identity()) < 1e-12);
}

TEST_CASE("(15b) with too few or collinear points reports the fit status", "[grip]") {
  std::mt19937 rng(3);
  const Cell c = make_cell(rng);
  TaughtGrip taught = teach(c);
  taught.p_C1.resize(2);
  const RelativeGrip r = grip_relative(taught, std::vector<Vec3>(taught.p_C1), Transform::Identity());
  CHECK_FALSE(r.ok());
  CHECK(r.camera_motion.status == FitStatus::TooFewPoints);
  taught.p_C1 = {Vec3(0, 0, 0.4), Vec3(0.01, 0, 0.4), Vec3(0.02, 0, 0.4)};
  CHECK(grip_relative(taught, taught.p_C1, Transform::Identity()).camera_motion.status == FitStatus::Degenerate);
  Transform bad = Transform::Identity();
  bad.matrix()(0, 0) = NAN;
  CHECK_THROWS_AS(grip_exterior(taught, bad, Transform::Identity()), std::invalid_argument);
}

TEST_CASE("LIN path is straight, evenly stepped and ends exactly at Ga", "[grip]") {
  const Transform A = make_transform(rotation_from_euler_zyx({0.0, 0.0, 0.0}), Vec3(1.0, 0.0, 0.5));
  const Transform B = make_transform(rotation_from_euler_zyx({0.4, 0.0, 0.0}), Vec3(1.0, 0.0, 0.4));
  const std::vector<Transform> path = lin_path(A, B, 0.01);
  REQUIRE(path.size() == 11);
  CHECK(max_abs_diff(path.front(), A) < 1e-15);
  CHECK(max_abs_diff(path.back(), B) == 0.0);
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Vec3 d = path[i].translation() - path[i - 1].translation();
    CHECK(d.norm() == Approx(0.01).epsilon(1e-9));
    CHECK(d.normalized().dot(Vec3(0, 0, -1)) == Approx(1.0));
    CHECK(rotation_distance(path[i].linear(), path[i - 1].linear()) == Approx(0.04).epsilon(1e-9));
  }
  // A pure rotation is stepped by angle.
  const std::vector<Transform> turn = lin_path(A, make_transform(rotation_from_euler_zyx({1.0, 0, 0}), A.translation()), 0.01, 0.1);
  CHECK(turn.size() == 11);
  CHECK_THROWS_AS(lin_path(A, B, 0.0), std::invalid_argument);
  const GripMotion m = grip_motion({Transform::Identity(), A, B}, 0.05, 1.0);
  CHECK(max_abs_diff(m.ptp_target, A) == 0.0);
  CHECK(m.lin_targets.size() == 3);
}

TEST_CASE("planar_motion keeps a plane's motions exactly and drops the rest", "[grip]") {
  std::mt19937 rng(2212);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vec3 n = Vec3(0.1, -0.2, 1.0).normalized();  // a slightly tilted table
  // Two directions in the plane.
  const Vec3 e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  const Vec3 pivot(1.1, 0.2, 0.45);
  for (int i = 0; i < 50; ++i) {
    // A motion of the plane: a turn about n through any point, a slide in the plane.
    const Vec3 through(u(rng), u(rng), u(rng));
    Transform planar = Transform::Identity();
    planar.linear() = rotation_exp(3.0 * u(rng) * n);
    planar.translation() = through - planar.linear() * through + 0.3 * u(rng) * e1 + 0.3 * u(rng) * e2;
    const PlanarMotion kept = planar_motion(planar, n, pivot);
    CHECK(max_abs_diff(kept.D_R, planar) < 1e-12);
    CHECK(kept.tilt_rad < 1e-9);
    CHECK(std::abs(kept.height_m) < 1e-12);
    // The same motion tilted about an axis in the plane through the pivot and lifted along n: the tilt and
    // the lift are reported and dropped, the turn and the pivot's slide kept.
    const double tilt = 0.05 * u(rng), lift = 0.01 * u(rng);
    const Vec3 axis = (u(rng) * e1 + u(rng) * e2).normalized();
    const Vec3 moved = planar * pivot;
    const Transform off = make_transform(rotation_exp(tilt * axis), moved + lift * n - rotation_exp(tilt * axis) * moved) * planar;
    const PlanarMotion k = planar_motion(off, n, pivot);
    CHECK(k.tilt_rad == Approx(std::abs(tilt)).margin(1e-9));
    CHECK(k.height_m == Approx(lift).margin(1e-12));
    // The turn about n kept (a tilt about an axis in the plane, after the turn, is exactly a swing); the
    // pivot lands where the measured motion put it, on its taught height.
    CHECK(rotation_distance(k.D_R.linear(), planar.linear()) < 1e-9);
    CHECK((k.D_R * pivot - moved).norm() < 1e-12);
    // Every point of the part keeps its height above the plane.
    for (int j = 0; j < 5; ++j) {
      const Vec3 p = pivot + 0.1 * Vec3(u(rng), u(rng), u(rng));
      CHECK(n.dot(k.D_R * p - p) == Approx(0).margin(1e-12));
    }
  }
  CHECK_THROWS_WITH(planar_motion(Transform::Identity(), Vec3(0, 0, 2), pivot), Catch::Contains("unit vector"));
  CHECK_THROWS_AS(planar_motion(Transform::Identity(), Vec3(0, 0, NAN), pivot), std::invalid_argument);
}
