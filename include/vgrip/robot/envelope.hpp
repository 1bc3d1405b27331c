// The cell's motion envelope: where the TCP may be sent (a box in the robot base) and how fast a command
// may ask the arm to move. Checked on both sides of the command link — the planner before it sends, the
// arm before it executes (and in TRACK on every extrapolated target) — so neither a planner bug nor a
// command that slipped through can drive the gripper into the floor or the belt at speed.
#pragma once

#include <string>

#include "vgrip/robot/arm_command.hpp"

namespace vgrip {

struct Envelope {
  Vec3 tcp_min = Vec3(-3.0, -3.0, 0.0);  ///< m, in R (the KR 60-3 reaches about 2.0 m from its base)
  Vec3 tcp_max = Vec3(3.0, 3.0, 3.0);
  double max_speed_mps = 2.0;            ///< LIN/TRACK TCP speed limit a command may ask for, and a TRACK target's own speed
  double max_angular_speed_rps = 3.5;    ///< the same for rotation
  double max_joint_speed_frac = 1.0;     ///< PTP: of each joint's speed limit

  /// Throws std::invalid_argument when the envelope itself is malformed (min > max, NaN, non-positive speeds).
  void validate() const;
  /// "" when the TCP position p_RG lies in the box, else which bound it crosses.
  std::string tcp_violation(const Vec3& p_RG) const;
  /// "" when the command's speed limits (and a TRACK target's twist) are within the envelope.
  std::string speed_violation(const ArmCommand& c) const;
  /// Both checks for a command: its speeds, and its TCP target (a joint target's through arm's forward
  /// kinematics and the tool X_FG); "" for HOLD and STOP, and for a command within the envelope.
  std::string violation(const ArmCommand& c, const ArmModel& arm, const Transform& X_FG) const;
};

}  // namespace vgrip
