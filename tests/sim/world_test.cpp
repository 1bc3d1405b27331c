#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/robot/trajectory.hpp"
#include "vgrip/sim/world.hpp"

using namespace vgrip;
using namespace vgrip::sim;

namespace {
constexpr double kDeg = M_PI / 180.0;
double pose_err(const Transform& a, const Transform& b) { return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff(); }

// Runs a PTP profile through the motors, then lets the arm settle.
void run_ptp(World& w, const Joints& q1, double settle = 0.3) {
  const PtpProfile p(w.joint_positions(), q1, w.config().limits, 0.5);
  const double t0 = w.time();
  while (w.time() - t0 < p.duration() + settle) {
    const JointSample s = p.at(w.time() - t0 + w.config().dt);
    w.set_joint_targets(s.q, s.qd);
    w.step();
  }
}
}  // namespace

TEST_CASE("the simulated arm's flange is where the kinematic model puts it", "[sim]") {
  WorldConfig cfg;
  cfg.with_belt = false;
  World w(cfg);
  const ArmModel model(cfg.geometry, cfg.limits);
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    Joints q;
    for (int i = 0; i < 6; ++i) {
      std::uniform_real_distribution<double> u(cfg.limits.lower[i], cfg.limits.upper[i]);
      q[i] = u(rng);
    }
    w.reset_joints(q);
    CHECK(pose_err(w.X_RF(), model.forward(q)) < 1e-9);
  }
}

TEST_CASE("joint motors follow a PTP profile under gravity and stop on target within 0.1 mm", "[sim]") {
  WorldConfig cfg;
  cfg.with_belt = false;
  World w(cfg);
  const ArmModel model(cfg.geometry, cfg.limits);
  Joints q1;
  q1 << 40 * kDeg, -70 * kDeg, 110 * kDeg, 30 * kDeg, 45 * kDeg, -60 * kDeg;
  run_ptp(w, q1);
  CHECK((w.X_RF().translation() - model.forward(q1).translation()).norm() < 1e-4);
  CHECK(rotation_distance(w.X_RF().linear(), model.forward(q1).linear()) < 1e-4);
  CHECK(w.joint_velocities().norm() < 1e-3);
}

TEST_CASE("a part on the belt moves at belt speed, and follows a speed change", "[sim]") {
  WorldConfig cfg;
  World w(cfg);
  const BeltConfig& b = cfg.belt;
  const int id = w.add_part(PartSpec{}, Transform(Eigen::Translation3d(b.centre + Vec3(0, -1.0, 0.031))));
  for (int k = 0; k < 1500; ++k) w.step();
  const Vec3 d = b.direction.normalized();
  CHECK(w.part_velocity(id).dot(d) == Approx(0.2).epsilon(0.01));
  const Vec3 p0 = w.part_pose(id).translation();
  for (int k = 0; k < 1000; ++k) w.step();
  CHECK((w.part_pose(id).translation() - p0).dot(d) == Approx(0.2).epsilon(0.01));  // 1 s at 0.2 m/s
  CHECK(std::abs(w.part_pose(id).translation().z() - p0.z()) < 1e-3);             // stays on the belt
  w.set_belt_speed(0.5);
  for (int k = 0; k < 1000; ++k) w.step();
  CHECK(w.part_velocity(id).dot(d) == Approx(0.5).epsilon(0.01));
}

TEST_CASE("the gripper grasps a static part and lifts it with the flange", "[sim]") {
  WorldConfig cfg;
  cfg.with_belt = false;
  World w(cfg);
  const ArmModel model(cfg.geometry, cfg.limits);
  // A part on the floor, 1.4 m in front of the robot; the gripper comes from above (TCP z down).
  const Transform X_RW(Eigen::Translation3d(1.4, 0.2, 0.03));
  const int id = w.add_part(PartSpec{}, X_RW);
  for (int k = 0; k < 200; ++k) w.step();  // settle on the floor
  Transform X_RG = Transform::Identity();
  X_RG.linear() = rotation_from_euler_zyx({0, M_PI, 0});
  X_RG.translation() = w.part_pose(id).translation();
  const Transform X_RF = X_RG * cfg.X_FG.inverse();
  const IkResult ik = model.inverse(X_RF, ArmModel::home());
  REQUIRE(ik.ok());
  // Nothing between the jaws yet: they shut on nothing after the whole opening at jaw_speed, and open again.
  const auto run_jaws = [&](bool closing) {
    int steps = 0;
    while (!(closing ? w.jaws_closed() : w.jaws_open()) && steps < 5000) {
      w.step();
      ++steps;
    }
    return steps * cfg.dt;
  };
  w.close_gripper();
  CHECK(run_jaws(true) == Approx(cfg.jaw_max_opening / cfg.jaw_speed).margin(2 * cfg.dt));
  CHECK(w.jaw_opening() == 0);
  CHECK(w.held_part() == -1);
  w.open_gripper();
  CHECK(run_jaws(false) == Approx(cfg.jaw_max_opening / cfg.jaw_speed).margin(2 * cfg.dt));
  CHECK(w.jaw_opening() == Approx(cfg.jaw_max_opening));
  CHECK(w.gripper_contacts().empty());
  run_ptp(w, ik.q);
  CHECK(w.gripper_contacts().empty());  // the open fingers straddle the part, the palm stays above it
  // Around the part (10 cm along the jaws): held once a finger reaches it, the jaws stopped there.
  w.close_gripper();
  w.step();
  CHECK(w.held_part() == -1);  // not at once: the jaws take their time
  CHECK_FALSE(w.jaws_closed());
  const double t_close = cfg.dt + run_jaws(true);
  CHECK(w.held_part() == id);
  CHECK(w.jaw_opening() == Approx(0.10).margin(0.003));
  CHECK(t_close == Approx((cfg.jaw_max_opening - w.jaw_opening()) / cfg.jaw_speed).margin(2 * cfg.dt));
  CHECK(w.gripper_contacts().empty());  // the held part is not a collision
  Transform up = X_RF;
  up.translation().z() += 0.1;
  const IkResult ik2 = model.inverse(up, w.joint_positions());
  REQUIRE(ik2.ok());
  const double z0 = w.part_pose(id).translation().z();
  run_ptp(w, ik2.q);
  CHECK(w.part_pose(id).translation().z() - z0 == Approx(0.1).margin(1e-3));
  w.open_gripper();
  for (int k = 0; k < 500; ++k) w.step();
  CHECK(w.part_pose(id).translation().z() < z0 + 0.01);  // dropped back to the floor
  // 4 cm too low: the fingertips go into the floor and the palm into the part (a collision check only).
  Transform low = X_RF;
  low.translation().z() -= 0.04;
  const IkResult ik3 = model.inverse(low, w.joint_positions());
  REQUIRE(ik3.ok());
  run_ptp(w, ik3.q);
  std::vector<std::string> with;
  for (const GripperContact& c : w.gripper_contacts()) {
    with.push_back(c.with);
    CHECK(c.depth_m > 0);
    CHECK(c.depth_m < 0.05);
  }
  CHECK_THAT(with, Catch::VectorContains(std::string("floor")));
  CHECK_THAT(with, Catch::VectorContains("part" + std::to_string(id)));
}

TEST_CASE("a tilted part in a fixture stays exactly where it was put, until the gripper takes it", "[sim]") {
  WorldConfig cfg;
  cfg.with_belt = false;
  World w(cfg);
  const ArmModel model(cfg.geometry, cfg.limits);
  // 25 cm above the floor, tilted 10 deg about x and 5 deg about y: gravity would topple it without the fixture.
  Transform X_RW = Transform::Identity();
  X_RW.linear() = rotation_from_euler_zyx({0.3, 5 * M_PI / 180, 10 * M_PI / 180});
  X_RW.translation() = Vec3(1.4, 0.2, 0.25);
  PartSpec spec;
  spec.fixtured = true;
  const int id = w.add_part(spec, X_RW);
  for (int k = 0; k < 1000; ++k) w.step();
  CHECK(w.part_pose(id).isApprox(X_RW, 1e-12));
  // The gripper comes along the part's own -z, jaws along its x: the fixture lets go when the jaws close.
  Transform X_RG = X_RW;
  X_RG.linear() = X_RW.linear() * rotation_from_euler_zyx({0, M_PI, 0});
  const IkResult ik = model.inverse(X_RG * cfg.X_FG.inverse(), ArmModel::home());
  REQUIRE(ik.ok());
  run_ptp(w, ik.q);
  CHECK(w.gripper_contacts().empty());
  CHECK(w.part_pose(id).isApprox(X_RW, 1e-12));
  w.close_gripper();
  for (int k = 0; k < 1000 && !w.jaws_closed(); ++k) w.step();
  REQUIRE(w.held_part() == id);
  Transform up = X_RG * cfg.X_FG.inverse();
  up.translation().z() += 0.1;
  const IkResult ik2 = model.inverse(up, w.joint_positions());
  REQUIRE(ik2.ok());
  run_ptp(w, ik2.q);
  CHECK(w.part_pose(id).translation().z() - X_RW.translation().z() == Approx(0.1).margin(1e-3));
  w.open_gripper();
  for (int k = 0; k < 1000; ++k) w.step();
  CHECK(w.part_pose(id).translation().z() < 0.06);  // a free body now: it fell to the floor
}

TEST_CASE("closing jaws that meet a part they cannot hold pass through it, and the contact check sees it", "[sim]") {
  WorldConfig cfg;
  cfg.with_belt = false;
  World w(cfg);
  const ArmModel model(cfg.geometry, cfg.limits);
  const int id = w.add_part(PartSpec{}, Transform(Eigen::Translation3d(1.4, 0.2, 0.03)));
  for (int k = 0; k < 200; ++k) w.step();
  // The TCP 3.5 cm above the part's centre: too high to hold it (3 cm at most), but the fingertips, 2 cm
  // past the TCP, reach 1.5 cm into the part's top when they close.
  Transform X_RG = Transform::Identity();
  X_RG.linear() = rotation_from_euler_zyx({0, M_PI, 0});
  X_RG.translation() = w.part_pose(id).translation() + Vec3(0, 0, 0.035);
  const IkResult ik = model.inverse(X_RG * cfg.X_FG.inverse(), ArmModel::home());
  REQUIRE(ik.ok());
  run_ptp(w, ik.q);
  CHECK(w.gripper_contacts().empty());
  w.close_gripper();
  for (int k = 0; k < 1000 && !w.jaws_closed(); ++k) w.step();
  REQUIRE(w.jaws_closed());
  CHECK(w.held_part() == -1);
  CHECK(w.jaw_opening() == 0);
  const std::vector<GripperContact> touch = w.gripper_contacts();
  REQUIRE(touch.size() == 1);
  CHECK(touch[0].with == "part" + std::to_string(id));
  CHECK(touch[0].depth_m == Approx(0.015).margin(0.003));
}

TEST_CASE("jaws closing on a part the belt carries along the jaw axis hold it, whatever the phase of the step", "[sim]") {
  // The part moves towards one finger while they close: its width between them grows by 0.4 mm a step
  // as the opening shrinks by 0.4 mm. It was clear between them a step before they met it, so it is held;
  // twenty start positions 0.02 mm apart cover every phase of the meeting within a step.
  WorldConfig cfg;
  const ArmModel model(cfg.geometry, cfg.limits);
  const Vec3 tcp = cfg.belt.centre + Vec3(0, -0.2, 0.5 * kCellPartSize.z());
  Transform X_RG = Transform::Identity();
  X_RG.linear().col(0) = Vec3::UnitY();   // jaws along the belt
  X_RG.linear().col(1) = Vec3::UnitX();
  X_RG.linear().col(2) = -Vec3::UnitZ();  // tool axis down
  X_RG.translation() = tcp;
  const IkResult ik = model.inverse(X_RG * cfg.X_FG.inverse(), ArmModel::home());
  REQUIRE(ik.ok());
  for (int k = 0; k < 20; ++k) {
    World w(cfg);
    w.reset_joints(ik.q);
    w.set_joint_targets(ik.q, Joints::Zero());
    const int id = w.add_part(PartSpec{}, Transform(Eigen::Translation3d(tcp + Vec3(0, -0.055 + 2e-5 * k, 0.001))));
    for (int n = 0; n < 300; ++n) w.step();  // the open fingers let it pass (a collision check only)
    const double x0 = w.part_pose(id).translation().y() - tcp.y();
    w.close_gripper();
    for (int n = 0; n < 1000 && !w.jaws_closed(); ++n) w.step();
    INFO("start " << k << ": the part " << 1e3 * x0 << " mm past the TCP when the jaws began to close");
    REQUIRE(x0 > 0);
    CHECK(w.held_part() == id);
    const double x = w.part_pose(id).translation().y() - tcp.y();
    CHECK(w.jaw_opening() == Approx(2 * x + kCellPartSize.y()).margin(1e-3));  // its y edge across the jaws
  }
}

TEST_CASE("a retired part leaves the simulation: its last pose stays, nothing touches or holds it again", "[sim]") {
  WorldConfig cfg;
  cfg.with_belt = false;
  World w(cfg);
  const int a = w.add_part(PartSpec{}, Transform(Eigen::Translation3d(1.4, 0.2, 0.031)));
  const int b = w.add_part(PartSpec{}, Transform(Eigen::Translation3d(1.4, -0.2, 0.031)));
  for (int k = 0; k < 200; ++k) w.step();
  const Transform X_a = w.part_pose(a);
  w.retire_part(a);
  CHECK(w.part_retired(a));
  CHECK_FALSE(w.part_retired(b));
  CHECK(w.part_count() == 2);  // ids stay
  for (int k = 0; k < 200; ++k) w.step();
  CHECK(w.part_pose(a).isApprox(X_a, 0));
  CHECK(w.part_velocity(a).isZero());
  CHECK(w.nearest_part(X_a.translation()) == b);
  w.retire_part(a);  // again: nothing
  CHECK_THROWS_AS(w.retire_part(5), std::invalid_argument);
  // The closing jaws around where it lies meet nothing; the contact check does not see it.
  const ArmModel model(cfg.geometry, cfg.limits);
  Transform X_RG = Transform::Identity();
  X_RG.linear() = rotation_from_euler_zyx({0, M_PI, 0});
  X_RG.translation() = X_a.translation() - Vec3(0, 0, 0.02);  // the fingers would be inside it
  const IkResult ik = model.inverse(X_RG * cfg.X_FG.inverse(), ArmModel::home());
  REQUIRE(ik.ok());
  run_ptp(w, ik.q);
  for (const GripperContact& c : w.gripper_contacts()) CHECK(c.with != "part" + std::to_string(a));
  w.close_gripper();
  for (int k = 0; k < 1000 && !w.jaws_closed(); ++k) w.step();
  CHECK(w.held_part() == -1);
}
