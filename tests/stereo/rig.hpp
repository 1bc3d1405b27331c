// The chapter's stereo rigs for tests: 640x480, fx about 2160 px, baselines 220/330/450 mm, camera 2
// turned to look at a point `focus` metres ahead of camera 1.
#pragma once

#include <cmath>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/stereo/stereo.hpp"

namespace vgrip::test {

inline StereoRig chapter_rig(double baseline, double focus = 0.4, bool distortion = true) {
  StereoRig rig;
  rig.c1.width = rig.c2.width = 640;
  rig.c1.height = rig.c2.height = 480;
  rig.c1.intr = {2160, 2158, 0.3, 321.3, 242.1};
  rig.c2.intr = {2163, 2161, 0.0, 318.7, 239.4};
  if (distortion) {
    rig.c1.dist = {-0.21, 0.15, 1e-3, -5e-4, 0.02};
    rig.c2.dist = {-0.19, 0.11, -8e-4, 3e-4, 0.0};
  }
  // Camera 2 at +x, yawed towards the focus point on camera 1's axis.
  const double yaw = -std::atan2(baseline, focus);
  rig.X_C1C2 = make_transform(rotation_from_euler_zyx({0.002, yaw, -0.003}), Vec3(baseline, 0.004, 0.01));
  return rig;
}

}  // namespace vgrip::test
