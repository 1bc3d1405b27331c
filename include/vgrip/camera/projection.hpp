// The camera model as a template over the scalar type, for automatic differentiation (Ceres Jets).
// PinholeCamera::project is the double-precision reference; this must compute the same numbers.
#pragma once

#include "vgrip/camera/camera.hpp"

namespace vgrip {

/// Pixel of p_C (x, y, z with z > 0) through intrinsics and Plumb Bob distortion.
template <typename T>
void project_plumb_bob(const Intrinsics& K, const Distortion& d, const T* p, T* uv) {
  const T x = p[0] / p[2], y = p[1] / p[2];
  const T r2 = x * x + y * y;
  const T rad = T(1) + r2 * (T(d.k1) + r2 * (T(d.k2) + r2 * T(d.k3)));
  const T xd = x * rad + T(2 * d.p1) * x * y + T(d.p2) * (r2 + T(2) * x * x);
  const T yd = y * rad + T(d.p1) * (r2 + T(2) * y * y) + T(2 * d.p2) * x * y;
  uv[0] = T(K.fx) * xd + T(K.skew) * yd + T(K.cx);
  uv[1] = T(K.fy) * yd + T(K.cy);
}

}  // namespace vgrip
