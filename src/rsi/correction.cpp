#include "vgrip/rsi/correction.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vgrip::rsi {

namespace {
constexpr double kDeg = M_PI / 180.0;

/// The step that heads for a remaining distance d (one joint) from the previous step v0: as fast as
/// allowed, but never faster than it can still stop in before the goal.
double next_step(double d, double v0, double vmax, double amax) {
  // Stopping from a step v at amax per cycle covers v (v - amax) / (2 amax) after this step, plus up to
  // amax / 8 when v is not a whole multiple of amax: the largest v that still stops by the goal.
  const double room = std::max(0.0, std::abs(d) - 0.125 * amax);
  const double v_stop = std::sqrt(2 * amax * room + 0.25 * amax * amax) - 0.5 * amax;
  double v = std::clamp(d, -std::min(vmax, v_stop), std::min(vmax, v_stop));
  v = std::clamp(v, v0 - amax, v0 + amax);
  // The last bit: land on the goal once it is within what one cycle may still do.
  if (std::abs(d) <= amax && std::abs(d - v0) <= amax && std::abs(d) <= vmax) v = d;
  return v;
}
}  // namespace

CorrectionLimits CorrectionLimits::of(const JointLimits& l, double cycle_s, double max_step_deg) {
  if (!(cycle_s > 0)) throw std::invalid_argument("RSI cycle must be positive");
  CorrectionLimits c;
  c.max_step_rad = l.max_velocity * cycle_s;
  if (max_step_deg > 0) c.max_step_rad = c.max_step_rad.cwiseMin(Joints::Constant(max_step_deg * kDeg));
  c.max_step_change_rad = l.max_acceleration * cycle_s * cycle_s;
  return c;
}

AxisCorrection::AxisCorrection(const Joints& q_start, const CorrectionLimits& lim) : q_start_(q_start), lim_(lim) {
  if (!q_start.allFinite()) throw std::invalid_argument("RSI: the axes at start are not finite");
  if (!(lim.max_step_rad.array() > 0).all() || !(lim.max_step_change_rad.array() > 0).all())
    throw std::invalid_argument("RSI: correction limits must be positive");
}

std::array<double, 6> AxisCorrection::step(const Joints& q_goal) {
  for (int i = 0; i < 6; ++i) {
    const double a = lim_.max_step_change_rad[i], vmax = lim_.max_step_rad[i], v0 = step_[i];
    double v = 0;
    if (std::isfinite(q_goal[i])) {
      // In the frame of the goal, which moves by u a cycle (its step since the last cycle, fed forward):
      // close what is left after this cycle's u as if the goal stood still, then add u.
      const double u = std::isfinite(last_goal_[i]) ? std::clamp(q_goal[i] - last_goal_[i], -vmax, vmax) : 0.0;
      const double d = q_goal[i] - commanded()[i];
      v = u + next_step(d - u, v0 - u, 2 * vmax, a);
    }
    step_[i] = std::clamp(std::clamp(v, -vmax, vmax), v0 - a, v0 + a);
    corr_[i] += step_[i];
  }
  last_goal_ = q_goal;
  return ak_deg();
}

std::array<double, 6> AxisCorrection::hold() {
  return step(Joints::Constant(std::nan("")));
}

void AxisCorrection::stand_at(const Joints& correction) {
  corr_ = correction;
  step_.setZero();
  last_goal_ = Joints::Constant(std::nan(""));
}

std::array<double, 6> AxisCorrection::ak_deg() const {
  std::array<double, 6> ak{};
  for (int i = 0; i < 6; ++i) ak[static_cast<std::size_t>(i)] = corr_[i] / kDeg;
  return ak;
}

}  // namespace vgrip::rsi
