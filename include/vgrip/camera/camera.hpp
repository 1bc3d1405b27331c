// Pinhole camera with skew and the 5-coefficient Brown "Plumb Bob" distortion (chapter section 2.1)
// in OpenCV/Bouguet order, with projection Jacobians and an iterative undistortion that reports
// when it does not converge.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

using Vec2 = Eigen::Vector2d;
using Mat23 = Eigen::Matrix<double, 2, 3>;

/// K = [fx s cx; 0 fy cy; 0 0 1] in pixels. The skew s is K(0,1) in pixels as in OpenCV and
/// Hartley-Zisserman; Bouguet's toolbox stores alpha_c = s / fx. The chapter's eq. (6)-(8) drop the
/// skew entry that its eq. (7) has: we keep it everywhere.
struct Intrinsics {
  double fx = 1, fy = 1, skew = 0, cx = 0, cy = 0;
  Mat3 K() const;
  static Intrinsics from_K(const Mat3& K);
};

/// Brown / Plumb Bob coefficients in OpenCV order (k1, k2, p1, p2, k3). The chapter names them
/// k1, k2 (radial r^2, r^4), k3, k4 (tangential) and k5 (radial r^6), and its eq. (3)-(4) contain
/// typos (h^2 where r^2 = h is meant; a stray factor 2 and a swapped term in dy). vgrip uses the
/// standard model:
///   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
///   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y,   r^2 = x^2 + y^2.
struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool is_zero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
};

/// Normalised distorted coordinates of normalised ideal ones, with the 2x2 Jacobian if asked.
Vec2 distort(const Distortion& d, const Vec2& xn, Eigen::Matrix2d* J = nullptr);

/// Outcome of an undistortion: the normalised ideal coordinates when converged.
struct UndistortResult {
  bool converged = false;
  Vec2 xn = Vec2::Zero();
  int iterations = 0;
  double residual = 0;  ///< |distort(xn) - x_d| in normalised units at exit
};

struct UndistortOptions {
  double tolerance = 1e-12;  ///< on |distort(xn) - x_d|, normalised units (about 2e-9 px at f = 2000 px)
  int max_iterations = 20;
};

/// Inverts distort() by Gauss-Newton from xn = x_d. Reports non-convergence instead of guessing, also
/// when the only root lies beyond the fold of a strong distortion (an eigenvalue of the Jacobian <= 0 there).
UndistortResult undistort_normalized(const Distortion& d, const Vec2& xd, const UndistortOptions& opt = {});

/// A calibrated camera: image size, intrinsics, distortion.
struct PinholeCamera {
  int width = 0, height = 0;
  Intrinsics intr;
  Distortion dist;

  /// Pixel of a point p_C in the camera frame. Returns nullopt when z <= 0 (behind the camera).
  /// J, if given, receives d(pixel)/d(p_C). Throws std::invalid_argument on non-finite input.
  std::optional<Vec2> project(const Vec3& p_C, Mat23* J = nullptr) const;
  /// Pixel of normalised ideal coordinates (x/z, y/z).
  Vec2 pixel_from_normalized(const Vec2& xn) const;
  /// Normalised distorted coordinates of a pixel (K^-1, no undistortion).
  Vec2 distorted_normalized_from_pixel(const Vec2& px) const;
  /// Normalised ideal coordinates of a pixel; nullopt when the iteration does not converge.
  std::optional<Vec2> undistort(const Vec2& px, const UndistortOptions& opt = {}) const;
  /// Full result of undistorting a pixel.
  UndistortResult undistort_detailed(const Vec2& px, const UndistortOptions& opt = {}) const;
  /// Unit ray in the camera frame through a pixel; nullopt when undistortion fails.
  std::optional<Vec3> ray(const Vec2& px) const;
  bool in_image(const Vec2& px, double margin = 0) const;
  /// Throws std::invalid_argument naming the bad parameter (size, focal lengths, finiteness).
  void validate() const;
};

/// Thin-lens camera constant, eq. (5): f_C = f d / (d - f), for lens focal length f and object
/// distance d (same unit). Throws std::invalid_argument unless 0 < f < d.
double camera_constant_thin_lens(double f, double d);

}  // namespace vgrip
