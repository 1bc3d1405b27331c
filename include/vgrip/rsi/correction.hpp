// The axis correction an RSI sensor sends each cycle in absolute correction mode: AK = goal axes minus the
// axes at RSI_ON, in degrees, moved towards its goal no faster than each joint may move in one cycle and
// with a step that changes no faster than it may accelerate, so the controller never sees a jump it would
// refuse. The arm model's joints are KUKA's axes A1..A6 (same zero, same sign: robot/arm_model.hpp), in rad.
#pragma once

#include <array>
#include <cmath>

#include "vgrip/robot/arm_model.hpp"

namespace vgrip::rsi {

struct CorrectionLimits {
  Joints max_step_rad = Joints::Zero();         ///< per cycle
  Joints max_step_change_rad = Joints::Zero();  ///< per cycle, of the step
  /// Each joint's speed limit times the cycle and its acceleration limit times the cycle squared;
  /// max_step_deg > 0 lowers the step limit (never raises it).
  static CorrectionLimits of(const JointLimits& l, double cycle_s, double max_step_deg = 0);
};

class AxisCorrection {
 public:
  /// q_start: the axes when RSI was switched on (the first datagram's AIPos), rad.
  AxisCorrection(const Joints& q_start, const CorrectionLimits& lim);
  /// One cycle towards q_goal (rad), the goal's motion since the last cycle fed forward: the new
  /// correction in degrees as AK takes it. A joint whose goal is not finite decelerates to rest.
  std::array<double, 6> step(const Joints& q_goal);
  /// One cycle of bringing the correction to rest where it is (HOLD, STOP, no command): decelerates.
  std::array<double, 6> hold();
  /// The controller's axes stand at this correction (rad), at rest (it stopped the motion).
  void stand_at(const Joints& correction);
  /// The correction answered last (rad).
  const Joints& correction() const { return corr_; }
  /// The axes the correction commands now: q_start + correction (rad).
  Joints commanded() const { return q_start_ + corr_; }
  const Joints& q_start() const { return q_start_; }
  /// The last cycle's step (rad): zero once at rest.
  const Joints& last_step() const { return step_; }
  std::array<double, 6> ak_deg() const;

 private:
  Joints q_start_, corr_ = Joints::Zero(), step_ = Joints::Zero();
  Joints last_goal_ = Joints::Constant(std::nan(""));  ///< the previous cycle's goal (its step is fed forward)
  CorrectionLimits lim_;
};

}  // namespace vgrip::rsi
