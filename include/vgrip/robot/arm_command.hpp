// A motion command for the arm, as vgrip means it whatever carries it (LCM arm_command_t, a robot
// driver's own protocol): the mode, the target (TCP pose or joints) and the limits to move within.
#pragma once

#include "vgrip/geometry/se3.hpp"
#include "vgrip/robot/trajectory.hpp"

namespace vgrip {

enum class ArmMode { Hold, Stop, Ptp, Lin, Track };
const char* to_string(ArmMode m);

struct ArmCommand {
  ArmMode mode = ArmMode::Hold;
  bool joint_target = false;  ///< target is q, not X_RG
  Transform X_RG = Transform::Identity();
  Joints q = Joints::Zero();
  double speed_fraction = 0.5;  ///< PTP: of each joint's limits
  LinLimits lin;                ///< LIN and TRACK: TCP speed limits
  /// TRACK: the target's velocity in R (linear m/s, then angular rad/s) when the command was made; the
  /// arm moves the target on with it between commands (feed-forward), so it follows a belt without lag.
  Vec6 target_twist = Vec6::Zero();
};

/// TRACK: how long the arm moves a target on along its twist without a new command (then it holds the
/// target where it got to, until its watchdog stops the motion). A planner whose target is bound to stop
/// somewhere (the end of an approach) keeps the twist's share of that motion small enough that this much
/// extrapolation does not carry the target past it.
constexpr double kTrackExtrapolationS = 0.2;

}  // namespace vgrip
