// A triangulator bound to one rig: caches R, t, F and the inverse camera matrices so per-point
// cost is a few hundred flops (the bench's <= 0.2 us per point target).
#pragma once

#include "vgrip/stereo/stereo.hpp"

namespace vgrip {

class StereoTriangulator {
 public:
  /// Throws std::invalid_argument when a camera is invalid or the baseline is zero.
  explicit StereoTriangulator(const StereoRig& rig);
  Triangulation from_pixels(const Vec2& px1, const Vec2& px2, const TriangulationOptions& opt = {}) const;
  Triangulation from_normalized(const Vec2& xn1, const Vec2& xn2, const TriangulationOptions& opt = {}) const;
  const Mat3& F() const { return F_; }
  const StereoRig& rig() const { return rig_; }

 private:
  Triangulation solve(const Vec2& xn1, const Vec2& xn2, const TriangulationOptions& opt) const;
  StereoRig rig_;
  Mat3 R_;  // R_C1C2
  Vec3 t_;  // p_C1C2
  Transform X_C2C1_;
  Mat3 F_, K1_, K2_, K1inv_, K2inv_;
};

}  // namespace vgrip
