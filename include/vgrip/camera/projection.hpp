// The camera model as a template over the scalar type, for automatic differentiation (Ceres Jets).
// PinholeCamera::project is the double-precision reference; this must compute the same numbers.
#pragma once

#include "vgrip/camera/camera.hpp"

namespace vgrip {

/// Pixel of p_C (x, y, z with z > 0) through intrinsics k = (fx, fy, skew, cx, cy) and Plumb Bob
/// distortion d = (k1, k2, p1, p2, k3), all unknowns (camera calibration solves for them).
template <typename T>
void project_plumb_bob(const T* k, const T* d, const T* p, T* uv) {
  const T x = p[0] / p[2], y = p[1] / p[2];
  const T r2 = x * x + y * y;
  const T rad = T(1) + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  const T xd = x * rad + T(2) * d[2] * x * y + d[3] * (r2 + T(2) * x * x);
  const T yd = y * rad + d[2] * (r2 + T(2) * y * y) + T(2) * d[3] * x * y;
  uv[0] = k[0] * xd + k[2] * yd + k[3];
  uv[1] = k[1] * yd + k[4];
}

/// The same through a known camera.
template <typename T>
void project_plumb_bob(const Intrinsics& K, const Distortion& d, const T* p, T* uv) {
  const T k[5] = {T(K.fx), T(K.fy), T(K.skew), T(K.cx), T(K.cy)};
  const T dist[5] = {T(d.k1), T(d.k2), T(d.p1), T(d.p2), T(d.k3)};
  project_plumb_bob(k, dist, p, uv);
}

}  // namespace vgrip
