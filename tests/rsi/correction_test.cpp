// The per-cycle axis correction: within the step and step-change limits every cycle, on the goal when it
// stands still, following a goal that moves, decelerating to rest on hold, against closed-form profiles.
#include <catch2/catch.hpp>

#include <cmath>

#include "vgrip/rsi/correction.hpp"

using namespace vgrip;
using namespace vgrip::rsi;

namespace {
constexpr double kDeg = M_PI / 180.0;
const Joints kStart = (Joints() << 20, -80, 95, 0, 70, -20).finished() * kDeg;

/// Every cycle's step within the limits (a 1e-12 rad slack for rounding).
void check_limits(const Joints& step, const Joints& prev, const CorrectionLimits& lim) {
  CHECK(((step.cwiseAbs() - lim.max_step_rad).array() <= 1e-12).all());
  CHECK((((step - prev).cwiseAbs() - lim.max_step_change_rad).array() <= 1e-12).all());
}
}  // namespace

TEST_CASE("correction: the correction limits are the joints' speed and acceleration over one cycle", "[rsi]") {
  const JointLimits jl = JointLimits::kr60_3();
  const CorrectionLimits c = CorrectionLimits::of(jl, 0.004);
  CHECK(c.max_step_rad[0] == Approx(128 * kDeg * 0.004));
  CHECK(c.max_step_change_rad[3] == Approx(600 * kDeg * 0.004 * 0.004));
  const CorrectionLimits lowered = CorrectionLimits::of(jl, 0.012, 0.1);
  CHECK(lowered.max_step_rad[5] == Approx(0.1 * kDeg));                   // lowered
  const CorrectionLimits not_raised = CorrectionLimits::of(jl, 0.004, 10.0);
  CHECK(not_raised.max_step_rad[1] == Approx(102 * kDeg * 0.004));        // never raised
  CHECK_THROWS_AS(CorrectionLimits::of(jl, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(AxisCorrection(Joints::Constant(std::nan("")), c), std::invalid_argument);
}

TEST_CASE("correction: a goal 10 deg away is reached within the limits, in the time a trapezoid needs, without overshoot", "[rsi]") {
  const double cycle = 0.004;
  const CorrectionLimits lim = CorrectionLimits::of(JointLimits::kr60_3(), cycle);
  AxisCorrection c(kStart, lim);
  const Joints goal = kStart + (Joints() << 10, -10, 5, 30, 0, -2).finished() * kDeg;
  Joints prev = Joints::Zero();
  int cycles = 0;
  for (; cycles < 2000 && !((c.commanded() - goal).cwiseAbs().maxCoeff() < 1e-12 && c.last_step().isZero()); ++cycles) {
    c.step(goal);
    check_limits(c.last_step(), prev, lim);
    prev = c.last_step();
    // Never past the goal (each joint moves monotonically towards it).
    for (int i = 0; i < 6; ++i) CHECK((goal[i] - c.commanded()[i]) * (goal[i] - kStart[i]) >= -1e-12);
  }
  // A1: 10 deg at 128 deg/s and 300 deg/s^2 is a triangle (no cruise): 2 sqrt(d / a) = 0.365 s; the
  // discrete profile lands within a few cycles of it. A4: 30 deg at 260 deg/s, 600 deg/s^2: 0.447 s.
  const double t_a4 = 2 * std::sqrt(30.0 / 600.0);
  CHECK(cycles * cycle == Approx(t_a4).margin(6 * cycle));
  const std::array<double, 6> ak = c.ak_deg();
  CHECK(ak[0] == Approx(10).margin(1e-9));
  CHECK(ak[3] == Approx(30).margin(1e-9));
  CHECK(ak[5] == Approx(-2).margin(1e-9));
}

TEST_CASE("correction: a goal moving at constant speed is followed with no lag once caught up, and hold decelerates to rest", "[rsi]") {
  const double cycle = 0.004;
  const CorrectionLimits lim = CorrectionLimits::of(JointLimits::kr60_3(), cycle);
  AxisCorrection c(kStart, lim);
  const Joints rate = (Joints() << 40, -20, 10, 90, 5, -60).finished() * kDeg;  // rad/s, within every joint's speed
  Joints prev = Joints::Zero();
  for (int k = 1; k <= 500; ++k) {
    c.step(kStart + rate * (k * cycle));
    check_limits(c.last_step(), prev, lim);
    prev = c.last_step();
  }
  // After 2 s: on the moving goal, stepping at its rate.
  CHECK((c.commanded() - (kStart + rate * (500 * cycle))).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((c.last_step() - rate * cycle).cwiseAbs().maxCoeff() < 1e-12);
  // Hold: decelerates at the step-change limit to rest, then stays.
  int k = 0;
  for (; k < 1000 && !c.last_step().isZero(); ++k) {
    c.hold();
    check_limits(c.last_step(), prev, lim);
    prev = c.last_step();
  }
  // A4 at 90 deg/s stops at 600 deg/s^2 in 0.15 s.
  CHECK(k * cycle == Approx(0.15).margin(2 * cycle));
  const Joints rest = c.commanded();
  for (int n = 0; n < 10; ++n) c.hold();
  CHECK(c.commanded() == rest);
  // A goal that is not finite on one joint: that joint holds, the others go on.
  Joints g = rest + Joints::Constant(0.01);
  g[2] = std::nan("");
  for (int n = 0; n < 500; ++n) c.step(g);
  CHECK(c.commanded()[2] == rest[2]);
  CHECK(c.commanded()[0] == Approx(rest[0] + 0.01).margin(1e-12));
}
