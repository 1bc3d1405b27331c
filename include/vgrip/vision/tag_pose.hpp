// The tag half of the tracker (chapter section 3, steps 1 and 2): tag corners found in both images are
// matched by id and corner and checked against the epipolar constraint, triangulated with their
// covariance, and the part pose X_C1W is fitted to the part model — 3D-3D (Horn) to start, then the
// reprojection error in both cameras. With the part in one camera only, PnP on that camera's corners.
#pragma once

#include <string>
#include <optional>
#include <vector>

#include "vgrip/pose/multiview.hpp"
#include "vgrip/stereo/epipolar_monitor.hpp"
#include "vgrip/stereo/stereo.hpp"
#include "vgrip/stereo/triangulator.hpp"
#include "vgrip/vision/part_model.hpp"
#include "vgrip/vision/tag_detector.hpp"

namespace vgrip {

struct TagFeature {
  int id = 0;                 ///< tag id * 4 + corner (0..3 in TagPlacement::corners_W order)
  bool seen_c1 = false, seen_c2 = false;
  Vec2 px_c1 = Vec2::Zero(), px_c2 = Vec2::Zero();
  bool triangulated = false;
  Vec3 p_C1 = Vec3::Zero();
  Mat3 cov_C1 = Mat3::Zero();  ///< first-order, from pixel_sigma in both cameras
  double epipolar_err_px = 0;
};

struct TagPoseConfig {
  double pixel_sigma = 0.3;       ///< corner noise assumed for the covariances, px
  double epipolar_gate_px = 2.0;  ///< a match above it is not triangulated (and counts against the rig's health)
  double max_rms_px = 2.0;        ///< a pose fitting worse than this is not published
};

struct TagPoseResult {
  bool has_pose = false;
  bool mono = false;              ///< from one camera only
  Transform X_C1W = Transform::Identity();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double rms_px = 0;
  std::vector<TagFeature> features;
  int epipolar_rejects = 0;
  std::string message;            ///< why there is no pose
};

class TagPoseEstimator {
 public:
  TagPoseEstimator(const StereoRig& rig, const BoxPartModel& model, const TagPoseConfig& cfg = {});
  /// One camera: estimate() takes camera 2's detections empty (it throws std::invalid_argument otherwise).
  TagPoseEstimator(const PinholeCamera& camera, const BoxPartModel& model, const TagPoseConfig& cfg = {});
  /// Detections of camera 1 and camera 2 (tags not on the model are ignored). The monitor, if given,
  /// receives the epipolar error of every corner match. `prior` (the pose expected now, from the last
  /// ones) settles the planar-tag ambiguity when only one camera sees the part: of PnP's best solution
  /// and the one refined from the prior, the prior's is kept when it fits the pixels as well.
  TagPoseResult estimate(const std::vector<TagDetection>& c1, const std::vector<TagDetection>& c2,
                         EpipolarMonitor* monitor = nullptr, const std::optional<Transform>& prior = std::nullopt) const;

 private:
  StereoRig rig_;
  StereoTriangulator tri_;  // also holds the rig's fundamental matrix for the epipolar check
  BoxPartModel model_;
  TagPoseConfig cfg_;
  bool mono_ = false;
};

}  // namespace vgrip
