// 3D-3D pose (the chapter's relative orientation, section 2.3.2): the rigid X_AB that best maps
// points measured in B onto the same points measured in A, p_A = X_AB * p_B.
#pragma once

#include <string>
#include <vector>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

enum class FitStatus { Ok, TooFewPoints, Degenerate, InvalidInput, NoConvergence };
const char* to_string(FitStatus s);

/// Result of a pose fit: the estimate when status is Ok, and an explanation otherwise.
struct PoseFit {
  FitStatus status = FitStatus::InvalidInput;
  Transform X = Transform::Identity();
  double rms = 0;  ///< residual RMS (metres for 3D-3D, pixels for PnP)
  std::string message;
  bool ok() const { return status == FitStatus::Ok; }
};

enum class AbsoluteOrientationMethod {
  Horn,        ///< Horn 1987 closed form, unit quaternion, any n >= 3
  Svd,         ///< Arun 1987 / Umeyama 1991 SVD with the reflection fix
  ThreePoint,  ///< the chapter's analytic 3-point form: a 4th point from the cross product, solve
               ///< the 4x4 linear system, re-orthonormalise (section 3.2); uses the first 3 points
};
const char* to_string(AbsoluteOrientationMethod m);

struct AbsoluteOrientationOptions {
  AbsoluteOrientationMethod method = AbsoluteOrientationMethod::Horn;
  /// Points are degenerate (collinear or coincident) when the second singular value of the centred
  /// cloud is below this many metres RMS spread.
  double min_spread = 1e-6;
};

/// p_A[i] and p_B[i] are one physical point in frames A and B. Rejects fewer than 3 points,
/// mismatched sizes, non-finite values, and collinear or coincident sets with a status.
PoseFit absolute_orientation(const std::vector<Vec3>& p_A, const std::vector<Vec3>& p_B,
                             const AbsoluteOrientationOptions& opt = {});

}  // namespace vgrip
