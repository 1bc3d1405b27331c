// Executes arm commands the way a robot controller does: PTP (synchronised joint profile), LIN
// (straight TCP line), TRACK (follow a moving target with bounded speed), HOLD and STOP (decelerate
// within the joint limits). A command the arm cannot execute — out of reach, through a joint limit,
// through a singularity, outside the cell's envelope — is refused before any motion, and the arm holds;
// a TRACK target carried out of the envelope by its own twist is held at the envelope's boundary. The
// simulator drives its Bullet arm with it; the RSI node (rsi/) drives a KUKA controller's axes with it.
#pragma once

#include <optional>
#include <string>

#include "vgrip/robot/arm_command.hpp"
#include "vgrip/robot/envelope.hpp"

namespace vgrip {

struct ControllerStatus {
  ArmMode mode = ArmMode::Hold;
  bool moving = false;
  bool refused = false;       ///< the last command was refused
  std::string message;        ///< why
};

class ArmController {
 public:
  /// X_FG: the tool (gripper TCP) on the flange. dt: control period. envelope: where and how fast
  /// commands may move the TCP.
  ArmController(const ArmModel& model, const Transform& X_FG, double dt, const Envelope& envelope = {});
  /// Starts executing cmd from the measured joints q. Returns false (and holds) when it is refused.
  /// age_s: how long ago a TRACK target was made (the command's utime to now, the transport delay): the
  /// target has moved on with its twist meanwhile (taken within [0, kTrackExtrapolationS]; not finite: 0).
  bool command(const ArmCommand& cmd, const Joints& q_measured, double age_s = 0);
  /// Holds at q (the arm's joints when the controller starts, or after the arm was put somewhere).
  void reset(const Joints& q);
  /// The arm did not take the last step's targets (an RSI controller keeps its correction when an answer
  /// comes late): back to the state before that step, so the next one gives those targets again. The
  /// motion pauses for the period, as the arm did; a TRACK target goes on moving with its twist.
  void undo_step();
  /// The joint targets for the next control period.
  JointSample step();
  const ControllerStatus& status() const { return status_; }
  const Transform& X_FG() const { return X_FG_; }

 private:
  void hold(const std::string& why);
  const ArmModel& model_;
  Transform X_FG_;
  double dt_;
  Envelope envelope_;
  ControllerStatus status_;
  JointSample current_;
  double t_ = 0;
  std::optional<PtpProfile> ptp_;
  LinJointPath lin_;
  std::size_t lin_index_ = 0;
  ArmCommand track_;
  double track_age_ = 0;  ///< s since the TRACK target was given
  struct Before {          ///< the state before the last step (undo_step)
    JointSample current;
    double t = 0;
    std::size_t lin_index = 0;
    ArmMode mode = ArmMode::Hold;
    bool valid = false;
  } before_;
};

}  // namespace vgrip
