// What the experiment's two source files share (private to the verify module): poses as the pendant
// shows them and angle differences.
#pragma once

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/geometry/units.hpp"
#include "vgrip/verify/experiment.hpp"

namespace vgrip::verify_detail {

inline PoseKuka to_pose(const Transform& X) {
  const KukaFrame k = kuka_from_transform(X);
  return {{k.x_mm, k.y_mm, k.z_mm, k.a_deg, k.b_deg, k.c_deg}};
}

inline double angle_diff_deg(double a, double b) { return wrap_angle((a - b) * kDeg) / kDeg; }

}  // namespace vgrip::verify_detail
