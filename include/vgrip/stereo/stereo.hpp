// Calibrated stereo pair (section 2.3.1): triangulation by eq. (14), midpoint and optimal
// (Lindstrom's niter2) methods, and the epipolar geometry of the rig.
#pragma once

#include <optional>
#include <string>

#include "vgrip/camera/camera.hpp"

namespace vgrip {

/// Two calibrated cameras; Camera 1 is the reference. X_C1C2 = X_FC1^-1 * X_FC2.
struct StereoRig {
  PinholeCamera c1, c2;
  Transform X_C1C2 = Transform::Identity();
};

enum class TriangulationMethod {
  Linear,    ///< eq. (14): z1 M1^-1 x1 = R z2 M2^-1 x2 + t solved for both depths by least squares; point on ray 1
  Midpoint,  ///< midpoint of the common perpendicular of the two rays
  Optimal,   ///< Lindstrom 2010 niter2: corrects both image points onto the epipolar constraint
             ///< minimising their squared displacement in undistorted pixels, then intersects exactly
};

const char* to_string(TriangulationMethod m);

enum class TriangulationStatus { Ok, UndistortFailed, ParallelRays, BehindCamera, InvalidInput };
const char* to_string(TriangulationStatus s);

struct TriangulationOptions {
  TriangulationMethod method = TriangulationMethod::Optimal;
  double min_ray_angle = 1e-3;  ///< rad (0.057 deg): below it depth is unobservable and the result refused
};

struct Triangulation {
  TriangulationStatus status = TriangulationStatus::InvalidInput;
  Vec3 p_C1 = Vec3::Zero();
  double reproj_err_px[2] = {0, 0};  ///< distance between each measured pixel and the reprojected point
  double ray_angle = 0;              ///< angle between the two viewing rays, rad
  double depth[2] = {0, 0};          ///< z of the point in C1 and C2
  bool ok() const { return status == TriangulationStatus::Ok; }
};

/// Triangulates one match given as pixels (distorted, as measured).
Triangulation triangulate(const StereoRig& rig, const Vec2& px1, const Vec2& px2, const TriangulationOptions& opt = {});

/// Triangulates given normalised ideal coordinates (already undistorted). Reprojection errors are
/// then in normalised units times fx of each camera (pixels, ignoring distortion).
Triangulation triangulate_normalized(const StereoRig& rig, const Vec2& xn1, const Vec2& xn2,
                                     const TriangulationOptions& opt = {});

/// First-order covariance of a triangulated point, sigma^2 (J^T J)^-1 with J = d(px1, px2)/d(p_C1): the
/// Cramer-Rao bound of the rig for isotropic pixel noise pixel_sigma (px) in both images.
Mat3 triangulation_covariance(const StereoRig& rig, const Vec3& p_C1, double pixel_sigma);

/// Essential matrix E with xn2^T E xn1 = 0 for normalised coordinates: E = [t_C2C1]x R_C2C1.
Mat3 essential_matrix(const Transform& X_C1C2);
/// Fundamental matrix F with u2^T F u1 = 0 for undistorted pixels u = K xn: F = K2^-T E K1^-1.
Mat3 fundamental_matrix(const StereoRig& rig);

/// Line in image 2 (a u + b v + c = 0, (a, b) unit) on which the undistorted match of u1 lies.
Eigen::Vector3d epipolar_line(const Mat3& F, const Vec2& u1_undistorted);

/// Sampson distance (first-order geometric epipolar error) of an undistorted pixel pair, in pixels.
double sampson_distance(const Mat3& F, const Vec2& u1, const Vec2& u2);

/// Epipolar error of a measured (distorted) pixel pair: undistorts both, then Sampson distance in
/// undistorted pixels. nullopt when undistortion fails.
std::optional<double> epipolar_error(const StereoRig& rig, const Vec2& px1, const Vec2& px2);

/// The undistorted pixel K * (xn, 1) of a measured pixel (distortion removed, intrinsics kept).
std::optional<Vec2> undistorted_pixel(const PinholeCamera& cam, const Vec2& px);

}  // namespace vgrip
