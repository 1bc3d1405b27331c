// Kinematics of a 6R industrial arm with a spherical wrist and the KUKA KR 60-3's dimensions:
// forward kinematics, analytic inverse kinematics with all eight branches, a damped-least-squares
// fallback, and joint limits. Used by the simulator (the arm it simulates) and the planner (what the
// arm can reach). SI units: metres, radians.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

using Joints = Eigen::Matrix<double, 6, 1>;

/// Link lengths of the arm (see the header comment of ArmModel for the geometry).
struct ArmGeometry {
  double d1 = 0.815;   ///< base to shoulder (A2 axis) height
  double a1 = 0.350;   ///< A1 axis to A2 axis, horizontal
  double a2 = 0.850;   ///< A2 axis to A3 axis (upper arm)
  double a3 = 0.145;   ///< A3 axis to forearm axis (offset, above the forearm at home)
  double d4 = 0.820;   ///< A3 to wrist centre along the forearm
  double d6 = 0.170;   ///< wrist centre to flange
};

struct JointLimits {
  Joints lower, upper;  ///< rad
  Joints max_velocity;  ///< rad/s
  Joints max_acceleration;  ///< rad/s^2
  /// The KR 60-3's data-sheet ranges and speeds (see arm_model.cpp for the values and their source).
  static JointLimits kr60_3();
  bool within(const Joints& q, double tol = 1e-9) const;
  /// "" or which joint is outside its range, in degrees.
  std::string violation(const Joints& q, double tol = 1e-9) const;
};

/// Branch of an analytic solution: shoulder (front/back), elbow (up/down), wrist (A5 > 0 or < 0).
struct IkBranch {
  bool shoulder_back = false, elbow_down = false, wrist_flip = false;
};

struct IkSolution {
  Joints q;
  IkBranch branch;
};

/// Why an inverse kinematics request has no answer.
enum class IkStatus { Ok, OutOfReach, JointLimits, NoConvergence, InvalidInput };
const char* to_string(IkStatus s);

struct IkResult {
  IkStatus status = IkStatus::InvalidInput;
  Joints q = Joints::Zero();
  std::string message;
  bool wrist_singular = false;  ///< A5 within 1e-6 rad of 0: A4 + A6 is all that is determined
  bool ok() const { return status == IkStatus::Ok; }
};

/// A 6R arm with a spherical wrist. Conventions (home q = (0, -90, 90, 0, 0, 0) deg is KUKA's HOME
/// posture: upper arm up, forearm forward, flange facing +x, X_RF = {X 1340, Y 0, Z 1810, A 0, B 90, C 0}):
/// A1 turns about -z of the base (KUKA's sense), A2 and A3 about the arm's y axis (positive lowers the
/// arm), A4 about the forearm (-x of the forearm), A5 about the wrist's y, A6 about the flange's -z.
/// The senses of A4 and A6 are this model's; check them against the controller's $MACHINE.DAT before mapping a real
/// robot's joint values one to one (the Cartesian interface does not depend on them).
class ArmModel {
 public:
  explicit ArmModel(ArmGeometry g = {}, JointLimits lim = JointLimits::kr60_3());
  const ArmGeometry& geometry() const { return g_; }
  const JointLimits& limits() const { return lim_; }

  /// X_RF of joint values. Throws std::invalid_argument on non-finite q.
  Transform forward(const Joints& q) const;
  /// Poses of the six joint frames and the flange (7 transforms) for drawing and collision shapes.
  std::array<Transform, 7> link_frames(const Joints& q) const;
  /// 6x6 geometric Jacobian of the flange (rows: linear velocity, angular velocity in the base frame).
  Eigen::Matrix<double, 6, 6> jacobian(const Joints& q) const;

  /// Every analytic solution for X_RF (up to 8, before limits; A1, A4, A6 also +-2 pi where the range allows).
  std::vector<IkSolution> inverse_all(const Transform& X_RF) const;
  /// The solution within joint limits nearest to q_near (weighted joint distance); analytic first, then
  /// damped least squares from q_near when no analytic branch is valid. Unreachable or limited targets
  /// are a status, never an exception.
  IkResult inverse(const Transform& X_RF, const Joints& q_near) const;
  /// Damped least squares from q0 (at most `iterations`), within limits; for singular neighbourhoods.
  IkResult inverse_dls(const Transform& X_RF, const Joints& q0, int iterations = 200) const;

  /// The KUKA HOME posture.
  static Joints home();

 private:
  ArmGeometry g_;
  JointLimits lim_;
};

}  // namespace vgrip
