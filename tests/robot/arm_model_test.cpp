#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/robot/arm_model.hpp"

using namespace vgrip;

namespace {
constexpr double kDeg = M_PI / 180.0;
double pose_err(const Transform& a, const Transform& b) { return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff(); }

Joints random_joints(std::mt19937& rng, const JointLimits& l, double margin = 0.0) {
  Joints q;
  for (int i = 0; i < 6; ++i) {
    std::uniform_real_distribution<double> u(l.lower[i] + margin, l.upper[i] - margin);
    q[i] = u(rng);
  }
  return q;
}
}  // namespace

TEST_CASE("home is KUKA's HOME posture: flange at {X 1340, Y 0, Z 1810, A 0, B 90, C 0}", "[robot]") {
  const ArmModel arm;
  const KukaFrame f = kuka_from_transform(arm.forward(ArmModel::home()));
  CHECK(f.x_mm == Approx(1340).margin(1e-9));
  CHECK(f.y_mm == Approx(0).margin(1e-9));
  CHECK(f.z_mm == Approx(1810).margin(1e-9));
  CHECK(f.b_deg == Approx(90).margin(1e-6));
  // Positive A1 turns clockwise seen from above (KUKA): the flange moves to -y.
  Joints q = ArmModel::home();
  q[0] = 30 * kDeg;
  CHECK(arm.forward(q).translation().y() < -0.5);
  // Reach: stretched horizontally forward, the wrist centre is a1 + sqrt(d4^2 + a3^2) + a2 from A1.
  const ArmGeometry& g = arm.geometry();
  const std::vector<IkSolution> none =
      arm.inverse_all(make_transform(rotation_from_euler_zyx({0, M_PI / 2, 0}), Vec3(2.4, 0, 0.815)));
  CHECK(none.empty());
  CHECK(g.a1 + g.a2 + std::hypot(g.d4, g.a3) == Approx(2.0328).margin(1e-4));
}

TEST_CASE("every analytic IK branch reproduces the pose, over the workspace", "[robot]") {
  const ArmModel arm;
  std::mt19937 rng(1);
  int branches = 0, found_self = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Joints q = random_joints(rng, arm.limits());
    const Transform X = arm.forward(q);
    const std::vector<IkSolution> all = arm.inverse_all(X);
    REQUIRE_FALSE(all.empty());
    bool self = false;
    for (const IkSolution& s : all) {
      CHECK(pose_err(arm.forward(s.q), X) < 1e-9);
      if ((s.q - q).cwiseAbs().maxCoeff() < 1e-7) self = true;
      ++branches;
    }
    found_self += self;
    const IkResult r = arm.inverse(X, q);  // nearest to where it is: itself
    REQUIRE(r.ok());
    CHECK((r.q - q).cwiseAbs().maxCoeff() < 1e-7);
  }
  CHECK(found_self == 2000);
  CHECK(branches >= 8 * 2000);  // eight branches (and 2 pi twins) almost everywhere
}

TEST_CASE("IK near singularities: wrist (A5 = 0), stretched elbow, wrist over the A1 axis", "[robot]") {
  const ArmModel arm;
  Joints q = ArmModel::home();
  q[3] = 0.4;
  q[4] = 0.0;  // wrist singular: A4 and A6 are one rotation
  q[5] = -0.3;
  IkResult r = arm.inverse(arm.forward(q), q);
  REQUIRE(r.ok());
  CHECK(r.wrist_singular);
  CHECK(pose_err(arm.forward(r.q), arm.forward(q)) < 1e-9);
  CHECK(r.q[3] == Approx(0.4));  // A4 kept where it was
  for (double eps : {1e-3, 1e-6, 1e-9}) {
    q[4] = eps;
    r = arm.inverse(arm.forward(q), q);
    REQUIRE(r.ok());
    CHECK(pose_err(arm.forward(r.q), arm.forward(q)) < 1e-9);
  }
  // Elbow nearly stretched (q3 at the offset angle): the two elbow branches merge.
  q = ArmModel::home();
  q[2] = std::atan2(arm.geometry().a3, arm.geometry().d4) + 1e-7;
  r = arm.inverse(arm.forward(q), q);
  REQUIRE(r.ok());
  CHECK(pose_err(arm.forward(r.q), arm.forward(q)) < 1e-7);
  // Wrist centre on the A1 axis: A1 is free; any answer must still reach the pose.
  // Upper arm up, forearm bent back until the wrist centre is over the base: x = a1 + L3 cos(q2 + q3 - beta) = 0.
  const ArmGeometry& g = arm.geometry();
  const double L3 = std::hypot(g.d4, g.a3), beta = std::atan2(g.a3, g.d4);
  q << 0.3, -M_PI / 2, beta + M_PI / 2 - std::acos(-g.a1 / L3), 0.2, 0.5, 0.1;
  const Transform X = arm.forward(q);
  const Vec3 pw = X.translation() - g.d6 * X.linear().col(2);
  CHECK(std::hypot(pw.x(), pw.y()) < 1e-12);
  r = arm.inverse(X, q);
  REQUIRE(r.ok());
  CHECK(pose_err(arm.forward(r.q), X) < 1e-8);
}

TEST_CASE("the Jacobian matches finite differences of the forward kinematics", "[robot]") {
  const ArmModel arm;
  std::mt19937 rng(2);
  for (int trial = 0; trial < 50; ++trial) {
    const Joints q = random_joints(rng, arm.limits(), 0.01);
    const Eigen::Matrix<double, 6, 6> J = arm.jacobian(q);
    const Transform X = arm.forward(q);
    for (int i = 0; i < 6; ++i) {
      Joints qh = q;
      qh[i] += 1e-7;
      const Transform Xh = arm.forward(qh);
      const Vec3 v = (Xh.translation() - X.translation()) / 1e-7;
      const Vec3 w = rotation_log(Xh.linear() * X.linear().transpose()) / 1e-7;
      CHECK((v - J.block<3, 1>(0, i)).norm() < 1e-5);
      CHECK((w - J.block<3, 1>(3, i)).norm() < 1e-5);
    }
  }
}

TEST_CASE("targets out of reach or only reachable through joint limits are refused with a reason", "[robot]") {
  const ArmModel arm;
  const IkResult far = arm.inverse(make_transform(Mat3::Identity(), Vec3(3.0, 0, 1.0)), ArmModel::home());
  CHECK(far.status == IkStatus::OutOfReach);
  CHECK_THAT(far.message, Catch::Contains("reach"));
  // Straight below the shoulder, close to the base: geometrically reachable only by bending A3 past its limit.
  const IkResult low = arm.inverse(make_transform(rotation_from_euler_zyx({0, M_PI / 2, 0}), Vec3(0.3, 0.0, 0.1)),
                                   ArmModel::home());
  CHECK_FALSE(low.ok());
  Transform bad = Transform::Identity();
  bad.matrix()(0, 3) = NAN;
  CHECK(arm.inverse(bad, ArmModel::home()).status == IkStatus::InvalidInput);
  Joints q = ArmModel::home();
  q[1] = 50 * kDeg;  // A2 upper limit is +35 deg
  CHECK_THAT(arm.limits().violation(q), Catch::Contains("A2"));
  CHECK_FALSE(arm.limits().within(q));
}

TEST_CASE("damped least squares converges from a nearby start and respects limits", "[robot]") {
  const ArmModel arm;
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.05);
  for (int trial = 0; trial < 50; ++trial) {
    const Joints q = random_joints(rng, arm.limits(), 0.2);
    Joints q0 = q;
    for (int i = 0; i < 6; ++i) q0[i] += n(rng);
    const IkResult r = arm.inverse_dls(arm.forward(q), q0);
    REQUIRE(r.ok());
    CHECK(pose_err(arm.forward(r.q), arm.forward(q)) < 1e-9);
    CHECK(arm.limits().within(r.q));
  }
}
