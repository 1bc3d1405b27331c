// Predictor of a rigid object's pose on SE(3) (chapter section 3.2, last paragraph): the origin of W
// by a constant-velocity or -acceleration Kalman filter (PointFilter), the orientation by an
// error-state filter on SO(3) with constant angular velocity. Both are gated together, so a bad pose
// is rejected whole; covariance grows while nothing arrives and the track ends after a set silence.
#pragma once

#include <optional>

#include "vgrip/geometry/se3.hpp"
#include "vgrip/track/point_filter.hpp"

namespace vgrip {

struct PoseFilterConfig {
  PointFilterConfig position;             ///< the object's origin; its gate, max_gated and silence rule both parts
  double rotation_sigma = 2e-3;           ///< rad, per axis, of a measured orientation
  double min_rotation_sigma = 0.5e-3;     ///< floor on a given rotation covariance, rad
  double angular_process_sigma = 0.05;    ///< white angular-acceleration spectral density, rad/s^2/sqrt(Hz)
  double initial_angular_velocity_sigma = 1.0;  ///< rad/s, before the second measurement
};

using Mat6 = Eigen::Matrix<double, 6, 6>;

class PoseFilter {
 public:
  explicit PoseFilter(const PoseFilterConfig& cfg = {});
  /// A measured pose X_RW of the object at time t (seconds, message time) in a frame where it moves
  /// smoothly (the robot base R, not the moving camera). The first one starts the track.
  /// cov: the measurement's 6x6 covariance of (v, w) for the right perturbation X_RW * exp(v, w) (what
  /// refine_multiview and the tracker give, rotated into R); without it the configured sigmas.
  UpdateResult update(double t, const Transform& X_RW, const Mat6* cov = nullptr);
  /// The pose extrapolated to t (>= the last update); covariance (translation, rotation) 6x6 in R.
  std::optional<Transform> predict(double t, Mat6* covariance = nullptr) const;
  /// Linear velocity of W's origin and angular velocity, both in R.
  std::optional<Vec6> velocity() const;
  bool active(double t) const { return position_.active(t); }
  double last_time() const { return position_.last_time(); }
  void reset();

 private:
  using Mat66 = Mat6;
  void propagate(double dt, Mat3& R, Vec3& w, Mat66& P) const;
  double rotation_mahalanobis2(double t, const Mat3& R_meas, const Mat3& Rcov) const;
  PoseFilterConfig cfg_;
  PointFilter position_;
  bool have_ = false;
  int gated_ = 0;
  Mat3 R_ = Mat3::Identity();  // orientation estimate
  Vec3 w_ = Vec3::Zero();      // angular velocity in R
  Mat66 P_ = Mat66::Zero();    // error state (theta, w), theta the left (world-frame) perturbation of R_
};

}  // namespace vgrip
