// The gripping loop (section 3.2): a grip taught at the Look position, and the exterior-orientation
// (15a) and relative-orientation (15b) updates that move it to wherever the part is now.
#pragma once

#include <vector>

#include "vgrip/geometry/transform.hpp"
#include "vgrip/pose/absolute_orientation.hpp"

namespace vgrip {

/// What teaching records. With the camera rigidly on the flange X_GC1 is constant, so X_GpC1p = X_GC1.
struct TaughtGrip {
  Transform X_C1G = Transform::Identity();   ///< camera 1 to gripper TCP: X_FC1^-1 * X_FG
  Transform X_GGb = Transform::Identity();   ///< Look-position TCP to before-grip Gb (PTP target)
  Transform X_GbGa = Transform::Identity();  ///< before-grip to after-grip Ga (LIN, constant)
  Transform X_C1W = Transform::Identity();   ///< (15a) object pose seen from camera 1 at Look
  std::vector<Vec3> p_C1;                    ///< (15b) feature points in camera 1 at Look

  /// From the hand-eye and tool calibrations and the taught robot poses (all in the robot base R).
  static TaughtGrip from_robot_poses(const Transform& X_FC1, const Transform& X_FG, const Transform& X_RF_look,
                                     const Transform& X_RGb, const Transform& X_RGa);
};

/// Where to send the gripper: the motion X_GpGb from the current TCP, and the robot targets.
struct GripTargets {
  Transform X_GpGb;  ///< eq. (15a)/(15b): the PTP motion from the current TCP Gp to Gb
  Transform X_RGb;   ///< before-grip pose in the robot base = X_RGp * X_GpGb
  Transform X_RGa;   ///< after-grip pose = X_RGb * X_GbGa
};

/// Eq. (15a): X_GpGb = X_GpC1p * X_C1pW * X_WC1 * X_C1G * X_GGb, from the object pose X_C1pW measured
/// at the current position (exterior orientation). X_RGp is the current TCP in the robot base.
GripTargets grip_exterior(const TaughtGrip& taught, const Transform& X_C1pW, const Transform& X_RGp);

/// Eq. (15b): X_GpGb = X_GpC1p * X_C1pC1 * X_C1G * X_GGb, where the camera motion X_C1C1p is the
/// 3D-3D fit of the taught points p_C1 to the points p_C1p measured now (same order). Returns the
/// fit's status when the points are too few or degenerate.
struct RelativeGrip {
  PoseFit camera_motion;  ///< X = X_C1C1p
  GripTargets targets;
  bool ok() const { return camera_motion.ok(); }
};
RelativeGrip grip_relative(const TaughtGrip& taught, const std::vector<Vec3>& p_C1p, const Transform& X_RGp,
                           const AbsoluteOrientationOptions& opt = {});

/// Eq. (15b) given the camera motion X_C1C1p directly.
GripTargets grip_relative(const TaughtGrip& taught, const Transform& X_C1C1p, const Transform& X_RGp);

/// A part lying flat on a plane (a belt, a table) can only slide on it and turn about its normal: three
/// of the six degrees of freedom. planar_motion keeps a measured motion D_R of the part (part now = D_R *
/// part taught, in the robot base) to those three: the turn of D_R about the unit normal n_R (the twist of
/// a swing-twist split), and the slide that takes pivot_R where D_R takes it, less its part along n_R. The
/// height, roll and pitch vision measures (its least accurate directions at a camera looking down on the
/// part) are dropped; every point of the part keeps its taught height. Throws std::invalid_argument for
/// an n_R that is not a unit vector.
struct PlanarMotion {
  Transform D_R;            ///< the motion kept
  double tilt_rad = 0;      ///< the swing dropped: how far D_R tilts the part off the plane
  double height_m = 0;      ///< how far D_R lifts pivot_R off its taught height (signed, along n_R)
};
PlanarMotion planar_motion(const Transform& D_R, const Vec3& n_R, const Vec3& pivot_R);

/// LIN: poses on the straight line from X_RA to X_RB (position linear, orientation by slerp), both
/// ends included, no two consecutive poses more than step_m apart nor turned more than step_rad.
/// Throws std::invalid_argument for non-positive steps.
std::vector<Transform> lin_path(const Transform& X_RA, const Transform& X_RB, double step_m, double step_rad = 0.05);

/// The motion of a taught grip as the robot executes it: PTP to Gb, then LIN to Ga.
struct GripMotion {
  Transform ptp_target;               ///< X_RGb
  std::vector<Transform> lin_targets; ///< Gb ... Ga
};
GripMotion grip_motion(const GripTargets& t, double lin_step_m, double lin_step_rad = 0.05);

}  // namespace vgrip
