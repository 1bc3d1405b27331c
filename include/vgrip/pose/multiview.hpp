// Pose of an object seen by several calibrated cameras at once (a stereo rig): Levenberg-Marquardt on
// the reprojection error in every view, with the 6x6 covariance. The stereo counterpart of refine_pnp.
#pragma once

#include <vector>

#include "vgrip/pose/pnp.hpp"

namespace vgrip {

/// One camera's observations of model points: X_CR maps the reference frame (camera 1) into this camera.
struct PoseView {
  const PinholeCamera* camera = nullptr;
  Transform X_CR = Transform::Identity();
  std::vector<Vec3> p_W;
  std::vector<Vec2> px;
};

/// Refines X_RW (R: the reference camera) from a start pose over all views. pixel_sigma > 0 sets the
/// covariance scale; 0 takes it from the residuals. Needs at least 3 points in all.
PnpResult refine_multiview(const std::vector<PoseView>& views, const Transform& X_RW0, double pixel_sigma = 0,
                           int max_iterations = 30);

}  // namespace vgrip
