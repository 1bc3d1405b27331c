// Small checks on point sets shared by the pose solvers: finiteness, centroid, and the spread along
// the second principal axis (zero for collinear or coincident points).
#pragma once

#include <vector>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

bool all_finite(const std::vector<Vec3>& pts);
Vec3 centroid(const std::vector<Vec3>& pts);
/// RMS spread of the points along their second principal axis, metres.
double second_spread(const std::vector<Vec3>& pts);

}  // namespace vgrip
