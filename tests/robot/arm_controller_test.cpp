// ArmController on its own (no dynamics): the motion pauses where the arm did not take its targets for some
// periods (an RSI controller keeps its correction when an answer comes late) and goes on from there.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/robot/arm_controller.hpp"
#include "support/arm_commands.hpp"

using namespace vgrip;
using vgrip::testing::ptp_to;

namespace {
constexpr double kDeg = M_PI / 180.0;
constexpr double kDt = 0.004;
const Joints kStart = (Joints() << 10, -80, 100, 0, 40, 0).finished() * kDeg;
const Transform kFG(Eigen::Translation3d(0, 0, 0.2));

/// Runs ctl for `periods`, the arm taking every target except those of `held` periods from period `from`
/// on (the controller told so before its next step, as the RSI driver does). Checks every step the arm
/// takes against the joint speed limit; returns the axes and the periods until the motion ended.
std::pair<Joints, int> run(ArmController& ctl, const ArmModel& m, int from, int held, int periods,
                           const std::function<void(const Joints&)>& each = {}) {
  Joints q = kStart;
  bool not_taken = false;
  int ended = -1;
  for (int k = 0; k < periods; ++k) {
    if (not_taken) ctl.undo_step();
    const JointSample s = ctl.step();
    not_taken = k >= from && k < from + held;
    if (not_taken) continue;
    CHECK((((s.q - q).cwiseAbs() - m.limits().max_velocity * kDt).array() <= 1e-12).all());
    q = s.q;
    if (each) each(q);
    if (ended < 0 && ctl.status().mode == ArmMode::Hold) ended = k;
  }
  return {q, ended};
}
}  // namespace

TEST_CASE("undo_step: PTP and LIN paused mid-way go on from where the arm stood and end on their goals, later by the pause", "[robot]") {
  const ArmModel m;
  const ArmCommand ptp = ptp_to(kStart + (Joints() << 30, 0, -10, 0, 0, 0).finished() * kDeg);
  int ptp_periods = 0;
  for (int held : {0, 30}) {
    ArmController ctl(m, kFG, kDt);
    ctl.reset(kStart);
    REQUIRE(ctl.command(ptp, kStart));
    const auto [q, ended] = run(ctl, m, 60, held, 600, [&](const Joints& x) {
      CHECK((((x - kStart).cwiseAbs() - (ptp.q - kStart).cwiseAbs()).array() <= 1e-12).all());  // never past the goal
    });
    CHECK((q - ptp.q).cwiseAbs().maxCoeff() < 1e-12);
    if (held == 0) ptp_periods = ended;
    CHECK(ended == ptp_periods + held);
  }
  int lin_periods = 0;
  for (int held : {0, 25}) {
    ArmController ctl(m, kFG, kDt);
    ctl.reset(kStart);
    const Transform X0 = m.forward(kStart) * kFG;
    ArmCommand lin;
    lin.mode = ArmMode::Lin;
    lin.X_RG = X0;
    lin.X_RG.translation() += Vec3(0.0, 0.25, -0.1);
    REQUIRE(ctl.command(lin, kStart));
    const Vec3 dir = (lin.X_RG.translation() - X0.translation()).normalized();
    double off_line = 0;
    const auto [q, ended] = run(ctl, m, 40, held, 1500, [&](const Joints& x) {
      const Vec3 d = (m.forward(x) * kFG).translation() - X0.translation();
      off_line = std::max(off_line, (d - d.dot(dir) * dir).norm());
    });
    CHECK(((m.forward(q) * kFG).translation() - lin.X_RG.translation()).norm() < 1e-4);
    CHECK(off_line < 1e-4);
    if (held == 0) lin_periods = ended;
    CHECK(ended == lin_periods + held);
  }
}

TEST_CASE("undo_step: one step back only, none after a new command or a reset", "[robot]") {
  const ArmModel m;
  ArmController ctl(m, kFG, kDt);
  ctl.reset(kStart);
  REQUIRE(ctl.command(ptp_to(kStart + Joints::Constant(10 * kDeg)), kStart));
  for (int k = 0; k < 50; ++k) ctl.step();
  const Joints q49 = ctl.step().q;
  const Joints q50 = ctl.step().q;
  ctl.undo_step();
  ctl.undo_step();  // the second does nothing
  CHECK((ctl.step().q - q50).norm() == 0);
  ArmCommand stop;
  stop.mode = ArmMode::Stop;
  REQUIRE(ctl.command(stop, q50));
  ctl.undo_step();  // nothing to undo into the new motion: the STOP ramps from where the arm is
  const Joints s1 = ctl.step().q;
  CHECK((s1 - q50).norm() > 0);
  CHECK(((s1 - q50) - (q50 - q49)).cwiseAbs().maxCoeff() <= (m.limits().max_acceleration * kDt * kDt).maxCoeff() + 1e-12);
  ctl.reset(s1);
  ctl.undo_step();
  CHECK((ctl.step().q - s1).norm() == 0);
  CHECK(ctl.status().mode == ArmMode::Hold);
}

TEST_CASE("TRACK: the setpoint follows a moving target at the target's own instant, not a step ahead, from the "
          "command's age on",
          "[robot]") {
  const ArmModel m;
  const Transform X0 = m.forward(kStart) * kFG;
  const Vec6 twist = (Vec6() << 0, 0.3, 0, 0, 0, 0.2).finished();  // a belt at 0.3 m/s, the part turning on it
  const auto target = [&](double t) {
    return make_transform(rotation_exp(twist.tail<3>() * t) * X0.linear(), X0.translation() + twist.head<3>() * t);
  };
  for (const double dt : {0.001, 0.004}) {
    for (const double age : {0.0, 0.012}) {
      ArmController ctl(m, kFG, dt);
      ctl.reset(kStart);
      // A planner's TRACK commands every 20 ms, each made `age` before the arm takes it; step k runs from
      // k dt to (k + 1) dt, and its setpoint is for the step's end.
      const int n = static_cast<int>(std::lround(1.5 / dt)), every = static_cast<int>(std::lround(0.02 / dt));
      Joints q = kStart;
      for (int k = 0; k < n; ++k) {
        if (k % every == 0) {
          ArmCommand c;
          c.mode = ArmMode::Track;
          c.X_RG = target(k * dt - age);
          c.lin = LinLimits{1.5, 6.0, 2.5, 10.0};
          c.target_twist = twist;
          REQUIRE(ctl.command(c, q, age));
        }
        q = ctl.step().q;
      }
      const Transform X = m.forward(q) * kFG, T = target(n * dt);
      INFO("dt " << dt << " s, age " << age << " s: " << 1e3 * (X.translation() - T.translation()).transpose() << " mm off");
      CHECK((X.translation() - T.translation()).norm() < 1e-5);
      CHECK(rotation_distance(X.linear(), T.linear()) < 1e-5);
    }
  }
}
