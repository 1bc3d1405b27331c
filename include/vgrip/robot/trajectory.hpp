// Motion profiles the arm executes: PTP (synchronised joint-space trapezoids), LIN (straight TCP line
// with a trapezoidal speed profile on length and angle), and TRACK (following a moving target with
// bounded speed). Pure kinematics: the simulator runs them, a real controller has its own.
#pragma once

#include <optional>
#include <string>

#include "vgrip/geometry/se3.hpp"
#include "vgrip/robot/arm_model.hpp"

namespace vgrip {

/// Scalar trapezoidal (or triangular) profile from 0 to `distance` >= 0 with peak speed v and
/// acceleration a; rest to rest.
struct Trapezoid {
  double distance = 0, v = 0, a = 0;  ///< the profile's own peak speed and acceleration
  double t_acc = 0, t_total = 0;
  /// Fastest profile within v_max and a_max (both > 0).
  static Trapezoid fastest(double distance, double v_max, double a_max);
  /// A profile of the given total time and acceleration time (t_total >= 2 t_acc > 0).
  static Trapezoid timed(double distance, double t_total, double t_acc);
  double position(double t) const;
  double velocity(double t) const;
};

struct JointSample {
  Joints q, qd;
};

/// PTP: every joint starts and stops together (the slowest joint sets the time), within each joint's
/// velocity and acceleration limit scaled by speed_fraction in (0, 1].
class PtpProfile {
 public:
  PtpProfile(const Joints& q0, const Joints& q1, const JointLimits& lim, double speed_fraction = 1.0);
  JointSample at(double t) const;
  double duration() const { return t_total_; }

 private:
  Joints q0_, dir_;
  Joints dist_;
  double t_total_ = 0, t_acc_ = 0;
};

/// LIN: the flange moves on the straight line from X0 to X1 (orientation by slerp), the path parameter
/// following a trapezoid limited by linear and angular speed and acceleration.
struct LinLimits {
  double v = 0.5, a = 1.0;       ///< m/s, m/s^2
  double w = 1.0, alpha = 2.0;   ///< rad/s, rad/s^2
};
class LinProfile {
 public:
  LinProfile(const Transform& X0, const Transform& X1, const LinLimits& lim);
  Transform at(double t) const;
  double duration() const { return s_.t_total; }

 private:
  Transform X0_, X1_;
  Trapezoid s_;
};

/// Why a motion cannot be executed (the one shape of an expected failure: status, ok(), message).
enum class MotionStatus {
  NotRun,       ///< nothing computed yet
  Ok,
  Unreachable,  ///< a sample out of reach or outside the joint limits (IK failed; the message says how)
  JointSpeed,   ///< a sample needs a joint faster than its limit (a singularity on the way)
};
const char* to_string(MotionStatus s);

/// Joints along a LIN profile, solved by IK from the previous sample; reports the first sample that is
/// unreachable, outside the limits, or faster than the joints allow.
struct LinJointPath {
  MotionStatus status = MotionStatus::NotRun;
  std::string message;
  bool ok() const { return status == MotionStatus::Ok; }
  std::vector<Joints> q;  ///< one per dt
  double dt = 0;
};
LinJointPath lin_joint_path(const ArmModel& arm, const Joints& q0, const Transform& X_RF1, const LinLimits& lim,
                            double dt);

/// TRACK: one control step toward a moving target. The flange moves with the target's velocity
/// `feed_forward` (linear, angular, in R) plus a correction proportional to the remaining error (time
/// constant 1 / kTrackGain), the correction never faster than lets it stop on the target within lim.a
/// and lim.alpha, the whole within lim.v and lim.w; the joint step is clamped to the joint speed limits.
struct TrackStep {
  MotionStatus status = MotionStatus::NotRun;
  std::string message;
  bool ok() const { return status == MotionStatus::Ok; }
  Joints q;
};
constexpr double kTrackGain = 25.0;  ///< 1/s
TrackStep track_step(const ArmModel& arm, const Joints& q, const Transform& X_target, const LinLimits& lim, double dt,
                     const Vec6& feed_forward = Vec6::Zero());

}  // namespace vgrip
