#include <catch2/catch.hpp>
#include <cmath>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/robot/arm_controller.hpp"
#include "vgrip/sim/world.hpp"

using namespace vgrip;
using namespace vgrip::sim;

namespace {
constexpr double kDeg = M_PI / 180.0;

struct Cell {
  WorldConfig cfg;
  World world;
  ArmModel model;
  ArmController ctl;
  Cell() : cfg(make_cfg()), world(cfg), model(cfg.geometry, cfg.limits), ctl(model, cfg.X_FG, cfg.dt) {}
  static WorldConfig make_cfg() {
    WorldConfig c;
    c.with_belt = false;
    c.q_initial << 0, -80 * kDeg, 100 * kDeg, 0, 30 * kDeg, 0;
    return c;
  }
  void run(double seconds) {
    for (double t = 0; t < seconds; t += cfg.dt) {
      const JointSample s = ctl.step();
      world.set_joint_targets(s.q, s.qd);
      world.step();
    }
  }
  Transform tcp() const { return world.X_RF() * cfg.X_FG; }
};
}  // namespace

TEST_CASE("PTP and LIN commands end on target within 0.1 mm in the simulated arm", "[sim]") {
  Cell c;
  Transform goal = c.tcp();
  goal.translation() += Vec3(-0.2, 0.3, -0.25);
  ArmCommand ptp;
  ptp.mode = ArmMode::Ptp;
  ptp.X_RG = goal;
  REQUIRE(c.ctl.command(ptp, c.world.joint_positions()));
  c.run(4.0);
  CHECK(c.ctl.status().mode == ArmMode::Hold);
  CHECK((c.tcp().translation() - goal.translation()).norm() < 1e-4);
  ArmCommand lin;
  lin.mode = ArmMode::Lin;
  lin.X_RG = goal;
  lin.X_RG.translation() += Vec3(0, 0, -0.15);
  lin.lin.v = 0.25;
  REQUIRE(c.ctl.command(lin, c.world.joint_positions()));
  const Vec3 start = c.tcp().translation();
  double off_line = 0;
  for (int k = 0; k < 1500; ++k) {
    c.run(c.cfg.dt);
    const Vec3 p = c.tcp().translation() - start;
    off_line = std::max(off_line, std::hypot(p.x(), p.y()));
  }
  CHECK((c.tcp().translation() - lin.X_RG.translation()).norm() < 1e-4);
  CHECK(off_line < 5e-4);  // the TCP went straight down (servo lag included)
}

TEST_CASE("commands out of reach or through joint limits are refused and the arm holds", "[sim]") {
  Cell c;
  c.run(0.2);
  const Transform before = c.tcp();
  ArmCommand far;
  far.mode = ArmMode::Ptp;
  far.X_RG = Transform(Eigen::Translation3d(3.5, 0, 1.0));
  CHECK_FALSE(c.ctl.command(far, c.world.joint_positions()));
  CHECK(c.ctl.status().refused);
  CHECK_THAT(c.ctl.status().message, Catch::Contains("out of reach"));
  ArmCommand limits;
  limits.mode = ArmMode::Ptp;
  limits.joint_target = true;
  limits.q = ArmModel::home();
  limits.q[1] = 80 * kDeg;  // beyond A2's +35 deg
  CHECK_FALSE(c.ctl.command(limits, c.world.joint_positions()));
  CHECK_THAT(c.ctl.status().message, Catch::Contains("A2"));
  c.run(0.5);
  CHECK((c.tcp().translation() - before.translation()).norm() < 1e-4);  // it never moved
}

TEST_CASE("STOP decelerates within the limits, and TRACK follows a moving target", "[sim]") {
  Cell c;
  ArmCommand ptp;
  ptp.mode = ArmMode::Ptp;
  ptp.joint_target = true;
  ptp.q << 60 * kDeg, -60 * kDeg, 80 * kDeg, 20 * kDeg, 40 * kDeg, 10 * kDeg;
  ptp.speed_fraction = 1.0;
  REQUIRE(c.ctl.command(ptp, c.world.joint_positions()));
  c.run(0.8);
  REQUIRE(c.ctl.status().moving);
  ArmCommand stop;
  stop.mode = ArmMode::Stop;
  c.ctl.command(stop, c.world.joint_positions());
  Joints prev = c.ctl.step().qd;
  int steps = 1;
  while (c.ctl.status().moving && steps < 5000) {
    const JointSample s = c.ctl.step();
    for (int i = 0; i < 6; ++i) {
      CHECK(std::abs(s.qd[i]) <= std::abs(prev[i]) + 1e-12);  // only slowing down
      CHECK(std::abs(s.qd[i] - prev[i]) <= c.cfg.limits.max_acceleration[i] * c.cfg.dt + 1e-12);
    }
    prev = s.qd;
    ++steps;
  }
  CHECK_FALSE(c.ctl.status().moving);
  CHECK(steps < 2000);
  // TRACK: a target moving along y at 0.2 m/s.
  Cell t;
  const Transform X0 = t.tcp();
  ArmCommand tr;
  tr.mode = ArmMode::Track;
  tr.lin.v = 0.5;
  tr.lin.a = 4.0;
  double err = 0;
  for (int k = 0; k < 3000; ++k) {
    tr.X_RG = X0;
    tr.X_RG.translation() += Vec3(0, 0.2 * k * t.cfg.dt, 0);
    if (k % 4 == 0) REQUIRE(t.ctl.command(tr, t.world.joint_positions()));  // 250 Hz command updates
    t.run(t.cfg.dt);
    err = (t.tcp().translation() - tr.X_RG.translation()).norm();
  }
  CHECK(err < 0.2 / kTrackGain + 1e-3);  // bare targets: the proportional law's lag, 8 mm at 0.2 m/s
  // With the target's twist as feed-forward, camera-rate (30 Hz) commands follow a 0.5 m/s target
  // without the sawtooth that bare targets leave between updates.
  Cell f;
  const Transform F0 = f.tcp();
  ArmCommand ff;
  ff.mode = ArmMode::Track;
  ff.lin.v = 1.0;
  ff.target_twist << 0, 0.5, 0, 0, 0, 0;
  double worst = 0;
  for (int k = 0; k < 1200; ++k) {  // 0.6 m along y
    Transform X = F0;
    X.translation() += Vec3(0, 0.5 * k * f.cfg.dt, 0);
    if (k % 33 == 0) {
      ff.X_RG = X;
      REQUIRE(f.ctl.command(ff, f.world.joint_positions()));
    }
    f.run(f.cfg.dt);
    X.translation().y() += 0.5 * f.cfg.dt;
    if (k > 600) worst = std::max(worst, (f.tcp().translation() - X.translation()).norm());
  }
  INFO("worst following error at 0.5 m/s, 30 Hz commands with feed-forward: " << worst * 1e3 << " mm");
  CHECK(worst < 1e-3);
}

TEST_CASE("the arm refuses commands outside its envelope, and holds a TRACK target that leaves it at the boundary", "[sim]") {
  WorldConfig wc = Cell::make_cfg();
  World world(wc);
  ArmModel model(wc.geometry, wc.limits);
  const Transform X_RG0 = world.X_RF() * wc.X_FG;
  Envelope env;
  env.tcp_min = X_RG0.translation() - Vec3(0.3, 0.3, 0.1);  // 10 cm of room below the TCP
  env.tcp_max = X_RG0.translation() + Vec3(0.3, 0.3, 0.3);
  env.max_speed_mps = 1.0;
  ArmController ctl(model, wc.X_FG, wc.dt, env);
  ctl.reset(world.joint_positions());
  const auto run = [&](double seconds) {
    for (double t = 0; t < seconds; t += wc.dt) {
      const JointSample s = ctl.step();
      world.set_joint_targets(s.q, s.qd);
      world.step();
    }
  };
  // Into the floor of the envelope (reachable for the arm): refused, the arm holds.
  ArmCommand lin;
  lin.mode = ArmMode::Lin;
  lin.X_RG = X_RG0;
  lin.X_RG.translation().z() -= 0.2;
  CHECK_FALSE(ctl.command(lin, world.joint_positions()));
  CHECK_THAT(ctl.status().message, Catch::Contains("outside the envelope: TCP z"));
  // A PTP to joints whose TCP lies outside, and a LIN asking for more speed than the envelope allows.
  ArmCommand ptp;
  ptp.mode = ArmMode::Ptp;
  ptp.joint_target = true;
  ptp.q = world.joint_positions();
  ptp.q[1] += 20 * kDeg;
  CHECK_FALSE(ctl.command(ptp, world.joint_positions()));
  lin.X_RG = X_RG0;
  lin.X_RG.translation().z() -= 0.05;
  lin.lin.v = 1.5;
  CHECK_FALSE(ctl.command(lin, world.joint_positions()));
  run(0.5);
  CHECK((world.X_RF() * wc.X_FG).translation().isApprox(X_RG0.translation(), 1e-6));
  // Inside: executed.
  lin.lin.v = 0.5;
  REQUIRE(ctl.command(lin, world.joint_positions()));
  run(1.5);
  CHECK(((world.X_RF() * wc.X_FG).translation() - lin.X_RG.translation()).norm() < 1e-4);
  // TRACK with a target that its own twist carries down through the floor: the arm brakes onto the floor.
  ArmCommand tr;
  tr.mode = ArmMode::Track;
  tr.X_RG = world.X_RF() * wc.X_FG;
  tr.lin.v = 0.5;
  tr.target_twist << 0, 0, -0.4, 0, 0, 0;
  REQUIRE(ctl.command(tr, world.joint_positions()));
  run(0.5);  // commands stop coming; the arm extrapolates the target for at most 0.2 s (8 cm) only
  tr.X_RG.translation().z() -= 0.04;
  REQUIRE(ctl.command(tr, world.joint_positions()));
  run(1.0);
  CHECK_THAT(ctl.status().message, Catch::Contains("held at the envelope: TCP z"));
  const double z1 = (world.X_RF() * wc.X_FG).translation().z();
  run(0.1);
  CHECK(std::abs((world.X_RF() * wc.X_FG).translation().z() - z1) < 1e-4);  // at rest on the boundary
  CHECK((world.X_RF() * wc.X_FG).translation().z() > env.tcp_min.z() - 1e-3);
  CHECK((world.X_RF() * wc.X_FG).translation().z() < env.tcp_min.z() + 5e-3);
}

TEST_CASE("STOP keeps to the path: the joints brake together and the TCP runs out along its tangent", "[sim]") {
  // A TCP following a belt-speed target down and along (a blind approach) when its commands stop.
  Cell c;
  const Transform X0 = c.tcp();
  const Vec3 v(0.05, 0.25, -0.2);
  ArmCommand tr;
  tr.mode = ArmMode::Track;
  tr.lin.v = 1.0;
  tr.target_twist.head<3>() = v;
  for (int k = 0; k < 250; ++k) {
    tr.X_RG = X0;
    tr.X_RG.translation() += v * (k * c.cfg.dt);
    REQUIRE(c.ctl.command(tr, c.world.joint_positions()));
    c.run(c.cfg.dt);
  }
  ArmCommand stop;
  stop.mode = ArmMode::Stop;
  c.ctl.command(stop, c.world.joint_positions());
  const JointSample first = c.ctl.step();
  const Joints qd0 = first.qd;
  const Vec3 p0 = c.model.forward(first.q).translation(), dir = v.normalized();
  double T = 0;
  for (int i = 0; i < 6; ++i) T = std::max(T, std::abs(qd0[i]) / c.cfg.limits.max_acceleration[i]);
  double worst_turn = 0, off_tangent = 0;
  int steps = 1;
  while (c.ctl.status().moving && steps < 1000) {
    const JointSample s = c.ctl.step();
    if (s.qd.norm() > 0) worst_turn = std::max(worst_turn, 1.0 - s.qd.dot(qd0) / (s.qd.norm() * qd0.norm()));
    const Vec3 d = c.model.forward(s.q).translation() - p0;
    off_tangent = std::max(off_tangent, (d - d.dot(dir) * dir).norm());
    ++steps;
  }
  INFO("joint velocity direction turned by up to " << worst_turn << ", flange off the tangent by " << off_tangent * 1e3 << " mm");
  CHECK(worst_turn < 1e-12);
  CHECK(off_tangent < 2e-4);
  CHECK(steps * c.cfg.dt == Approx(T).margin(2 * c.cfg.dt));  // in the slowest joint's braking time
}
