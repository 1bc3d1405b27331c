// Predictors for moving features (chapter section 3.2, last paragraph): Kalman filters on a 3D point
// with constant-velocity or constant-acceleration motion, variable time steps, innovation gating,
// covariance that grows while nothing is measured, and a track that ends after a set silence. They
// extrapolate a feature from its exposure time to the time a command will act.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

enum class MotionModel { ConstantVelocity, ConstantAcceleration };

struct PointFilterConfig {
  MotionModel model = MotionModel::ConstantVelocity;
  double measurement_sigma = 0.3e-3;  ///< m, per axis
  double process_sigma = 0.5;         ///< white-noise jerk (CA) or acceleration (CV) spectral density, SI
  double gate_sigma = 4.0;            ///< a measurement beyond this many sigma (Mahalanobis) is rejected
  int max_gated = 3;                  ///< this many rejections in a row mean the motion changed, not outliers:
                                      ///< the filter widens its covariance and takes the measurement
  double min_measurement_sigma = 0.1e-3;  ///< floor on a given measurement covariance (model errors), m
  double max_silence_s = 0.5;         ///< no accepted measurement for this long: the track is dropped
  double initial_velocity_sigma = 1.0;  ///< m/s, before the second measurement
};

enum class UpdateResult { Accepted, Gated, OutOfOrder, Dropped, Invalid };

class PointFilter {
 public:
  explicit PointFilter(const PointFilterConfig& cfg = {});
  /// A measurement p of the point at time t (seconds, message time). The first one starts the track.
  /// R: its covariance (m^2) when the measurement knows it (a triangulated point); else measurement_sigma.
  UpdateResult update(double t, const Vec3& p, const Mat3* R = nullptr);
  /// The point extrapolated to time t (>= the last update), with its 3x3 covariance; nullopt without a track.
  std::optional<Vec3> predict(double t, Mat3* covariance = nullptr) const;
  std::optional<Vec3> velocity() const;
  bool active(double t) const;  ///< a track exists and was updated within max_silence_s of t
  double last_time() const { return t_; }
  void reset();
  /// Squared Mahalanobis distance of a measurement at t (>= last_time()) from the prediction; +inf without
  /// a track. For callers that gate several filters together (PoseFilter).
  double mahalanobis2(double t, const Vec3& p, const Mat3* R = nullptr) const;
  /// Multiplies the covariance by factor (> 1: trust the next measurements more, after a manoeuvre).
  void inflate(double factor) { P_ *= factor; }

 private:
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  void propagate(double dt, Vec9& x, Mat9& P) const;
  PointFilterConfig cfg_;
  bool have_ = false;
  int gated_ = 0;
  double t_ = 0;
  Vec9 x_ = Vec9::Zero();  // position, velocity, acceleration (acceleration stays 0 under CV)
  Mat9 P_ = Mat9::Zero();
};

}  // namespace vgrip
