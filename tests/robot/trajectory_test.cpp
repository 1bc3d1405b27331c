#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/robot/trajectory.hpp"

using namespace vgrip;

namespace {
constexpr double kDeg = M_PI / 180.0;
}

TEST_CASE("trapezoids reach their distance within their limits, triangle or not", "[robot]") {
  for (double d : {0.0, 0.001, 0.1, 1.0, 10.0}) {
    const Trapezoid p = Trapezoid::fastest(d, 0.5, 2.0);
    CHECK(p.position(p.t_total) == Approx(d));
    CHECK(p.position(p.t_total + 1) == Approx(d));
    double vmax = 0;
    for (double t = 0; t <= p.t_total; t += p.t_total / 1000 + 1e-12) vmax = std::max(vmax, p.velocity(t));
    CHECK(vmax <= 0.5 + 1e-12);
    CHECK(p.a <= 2.0);
  }
  CHECK_THROWS_AS(Trapezoid::fastest(1.0, 0.0, 1.0), std::invalid_argument);
}

TEST_CASE("PTP: joints start and stop together, within speed and acceleration limits, and end on target", "[robot]") {
  const ArmModel arm;
  std::mt19937 rng(1);
  for (int trial = 0; trial < 100; ++trial) {
    Joints q0, q1;
    for (int i = 0; i < 6; ++i) {
      std::uniform_real_distribution<double> u(arm.limits().lower[i], arm.limits().upper[i]);
      q0[i] = u(rng);
      q1[i] = u(rng);
    }
    const double frac = 0.3 + 0.7 * (trial % 4) / 3.0;
    const PtpProfile p(q0, q1, arm.limits(), frac);
    const double dt = 0.001;
    JointSample prev = p.at(0);
    CHECK((prev.q - q0).norm() < 1e-12);
    for (double t = dt; t <= p.duration() + dt; t += dt) {
      const JointSample s = p.at(t);
      for (int i = 0; i < 6; ++i) {
        CHECK(std::abs(s.qd[i]) <= arm.limits().max_velocity[i] * frac * (1 + 1e-9));
        CHECK(std::abs(s.qd[i] - prev.qd[i]) <= arm.limits().max_acceleration[i] * frac * dt * (1 + 1e-6) + 1e-12);
      }
      prev = s;
    }
    CHECK((p.at(p.duration()).q - q1).cwiseAbs().maxCoeff() < 1e-12);
    // Synchronised: every moving joint is still in motion just before the end.
    const JointSample late = p.at(p.duration() * 0.99);
    for (int i = 0; i < 6; ++i)
      if (std::abs(q1[i] - q0[i]) > 1e-3) CHECK(std::abs(late.qd[i]) > 0);
  }
}

TEST_CASE("LIN: the flange stays on the straight line, within speed limits, and ends within 0.1 mm", "[robot]") {
  const ArmModel arm;
  Joints q0 = ArmModel::home();
  q0[4] = 30 * kDeg;  // off the wrist singularity of HOME, where any turn of the flange needs A4 + A6 at once
  const Transform X0 = arm.forward(q0);
  Transform X1 = X0;
  X1.translation() += Vec3(-0.3, 0.25, -0.4);
  X1.linear() = X0.linear() * rotation_from_euler_zyx({0.0, 0.25, 0.2});
  LinLimits lim;
  lim.v = 0.4;
  const double dt = 0.004;
  const LinJointPath path = lin_joint_path(arm, q0, X1, lim, dt);
  INFO(path.message);
  REQUIRE(path.ok());
  const Vec3 dir = (X1.translation() - X0.translation()).normalized();
  Vec3 prev = X0.translation();
  for (const Joints& q : path.q) {
    const Vec3 p = arm.forward(q).translation();
    const Vec3 off = (p - X0.translation()) - dir * dir.dot(p - X0.translation());
    CHECK(off.norm() < 1e-9);                       // on the line
    CHECK((p - prev).norm() <= lim.v * dt + 1e-9);  // within the speed limit
    prev = p;
  }
  const Transform end = arm.forward(path.q.back());
  CHECK((end.translation() - X1.translation()).norm() < 1e-4);
  CHECK(rotation_distance(end.linear(), X1.linear()) < 1e-6);
}

TEST_CASE("LIN refuses a line that leaves the workspace, and TRACK follows with bounded speed", "[robot]") {
  const ArmModel arm;
  const Joints q0 = ArmModel::home();
  Transform far = arm.forward(q0);
  far.translation() += Vec3(1.5, 0, 0);
  const LinJointPath bad = lin_joint_path(arm, q0, far, {}, 0.004);
  CHECK_FALSE(bad.ok());  // it stretches the elbow into its singularity before it runs out of reach
  CHECK_THAT(bad.message, Catch::Contains("LIN"));
  // TRACK: a target moving at 0.3 m/s along y. Without feed-forward the proportional law lags by
  // v / kTrackGain (12 mm); with the target's twist as feed-forward it stays within one step.
  LinLimits lim;
  lim.v = 0.5;
  lim.a = 4.0;
  Joints q1 = q0;
  q1[4] = 30 * kDeg;  // off the wrist singularity
  for (const bool ff : {false, true}) {
    Joints q = q1;
    const Transform X0 = arm.forward(q1);
    Vec6 twist = Vec6::Zero();
    if (ff) twist[1] = 0.3;
    double max_step = 0, final_err = 0;
    for (int k = 0; k < 500; ++k) {
      Transform target = X0;
      target.translation() += Vec3(0.0, 0.3 * k * 0.004, -0.1);
      const Vec3 before = arm.forward(q).translation();
      const TrackStep s = track_step(arm, q, target, lim, 0.004, twist);
      REQUIRE(s.ok());
      q = s.q;
      max_step = std::max(max_step, (arm.forward(q).translation() - before).norm());
      final_err = (arm.forward(q).translation() - target.translation()).norm();
    }
    INFO("feed-forward " << ff << ": final error " << final_err * 1e3 << " mm");
    CHECK(max_step <= 0.5 * 0.004 + 1e-9);
    CHECK(final_err < (ff ? 0.3 * 0.004 + 1e-6 : 0.3 / kTrackGain + 1e-3));
  }
}
