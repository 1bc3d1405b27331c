// Arm commands the tests build again and again.
#pragma once

#include "vgrip/robot/arm_command.hpp"

namespace vgrip::testing {

/// A PTP to the joints q (the default speed fraction).
inline ArmCommand ptp_to(const Joints& q) {
  ArmCommand c;
  c.mode = ArmMode::Ptp;
  c.joint_target = true;
  c.q = q;
  return c;
}

}  // namespace vgrip::testing
