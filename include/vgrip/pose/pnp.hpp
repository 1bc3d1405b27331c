// 2D-3D pose (exterior orientation, section 2.3.2): X_CW from model points p_W and their measured
// pixels in a calibrated camera. OpenCV seeds it (SQPnP, IPPE, EPnP), RANSAC rejects outliers,
// and Levenberg-Marquardt on the full camera model (distortion, skew) refines it with a covariance.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "vgrip/camera/camera.hpp"
#include "vgrip/pose/absolute_orientation.hpp"

namespace vgrip {

enum class PnpSeed { SqPnP, Ippe, EPnP };
const char* to_string(PnpSeed s);

struct PnpOptions {
  PnpSeed seed = PnpSeed::SqPnP;
  bool refine = true;                ///< LM on reprojection error after the seed
  bool ransac = false;               ///< RANSAC over minimal 4-point samples before refining
  double ransac_threshold_px = 2.0;  ///< inlier threshold
  int ransac_iterations = 200;
  unsigned ransac_seed = 1;
  double pixel_sigma = 0;            ///< > 0: covariance from this noise; 0: from the residual RMS
};

struct PnpResult {
  PoseFit fit;                                 ///< fit.X = X_CW, fit.rms in pixels over inliers
  Eigen::Matrix<double, 6, 6> covariance;      ///< of the right-perturbation X_CW * exp(xi), xi = (v, w)
  std::vector<int> inliers;                    ///< indices used in the final fit
  int iterations = 0;                          ///< LM iterations
};

/// Needs n >= 4 (n >= 3 with IPPE on planar points); rejects non-finite input and degenerate
/// (collinear) model points with a status in fit.
PnpResult solve_pnp(const PinholeCamera& cam, const std::vector<Vec3>& p_W, const std::vector<Vec2>& px,
                    const PnpOptions& opt = {});

/// LM refinement of X_CW from a start pose; returns the covariance as in PnpResult.
PnpResult refine_pnp(const PinholeCamera& cam, const std::vector<Vec3>& p_W, const std::vector<Vec2>& px,
                     const Transform& X_CW0, double pixel_sigma = 0, int max_iterations = 30);

}  // namespace vgrip
