#include "vgrip/track/pose_filter.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

#include "vgrip/geometry/rotation.hpp"

namespace vgrip {

namespace {
PointFilterConfig ungated(PointFilterConfig c) {
  c.gate_sigma = std::numeric_limits<double>::infinity();  // PoseFilter gates position and orientation together
  return c;
}
}  // namespace

PoseFilter::PoseFilter(const PoseFilterConfig& cfg) : cfg_(cfg), position_(ungated(cfg.position)) {}

void PoseFilter::reset() {
  position_.reset();
  have_ = false;
  gated_ = 0;
  R_.setIdentity();
  w_.setZero();
  P_.setZero();
}

void PoseFilter::propagate(double dt, Mat3& R, Vec3& w, Mat66& P) const {
  // theta' = w, w' = white noise: F = [I dt I; 0 I], Q the constant-velocity discrete white noise.
  R = rotation_exp(w * dt) * R;
  Mat66 F = Mat66::Identity();
  F.block<3, 3>(0, 3) = dt * Mat3::Identity();
  const double s = cfg_.angular_process_sigma * cfg_.angular_process_sigma;
  Mat66 Q = Mat66::Zero();
  Q.block<3, 3>(0, 0) = s * dt * dt * dt / 3 * Mat3::Identity();
  Q.block<3, 3>(0, 3) = Q.block<3, 3>(3, 0) = s * dt * dt / 2 * Mat3::Identity();
  Q.block<3, 3>(3, 3) = s * dt * Mat3::Identity();
  P = F * P * F.transpose() + Q;
}

double PoseFilter::rotation_mahalanobis2(double t, const Mat3& R_meas, const Mat3& Rcov) const {
  Mat3 R = R_;
  Vec3 w = w_;
  Mat66 P = P_;
  propagate(t - last_time(), R, w, P);
  const Vec3 z = rotation_log(R_meas * R.transpose());
  const Mat3 S = P.block<3, 3>(0, 0) + Rcov;
  return z.dot(S.ldlt().solve(z));
}

UpdateResult PoseFilter::update(double t, const Transform& X_RW, const Mat6* cov) {
  if (!std::isfinite(t) || !X_RW.matrix().allFinite() || (cov && !cov->allFinite())) return UpdateResult::Invalid;
  const Mat3 R_meas = X_RW.linear();
  // The right perturbation's blocks in R: position R_RW * v, orientation (left, in R) R_RW * w.
  Mat3 Pcov, Rcov = cfg_.rotation_sigma * cfg_.rotation_sigma * Mat3::Identity();
  const Mat3* Pp = nullptr;
  if (cov) {
    Pcov = R_meas * cov->block<3, 3>(0, 0) * R_meas.transpose();
    Rcov = R_meas * cov->block<3, 3>(3, 3) * R_meas.transpose() +
           cfg_.min_rotation_sigma * cfg_.min_rotation_sigma * Mat3::Identity();
    Pp = &Pcov;
  }
  if (!have_ || !position_.active(t)) {
    const UpdateResult r = position_.update(t, X_RW.translation(), Pp);  // starts (or restarts) the track
    R_ = R_meas;
    w_.setZero();
    P_.setZero();
    P_.block<3, 3>(0, 0) = Rcov;
    P_.block<3, 3>(3, 3) = std::pow(cfg_.initial_angular_velocity_sigma, 2) * Mat3::Identity();
    gated_ = 0;
    have_ = true;
    return r;
  }
  if (t < last_time()) return UpdateResult::OutOfOrder;
  const double gate2 = cfg_.position.gate_sigma * cfg_.position.gate_sigma;
  const double d2p = position_.mahalanobis2(t, X_RW.translation(), Pp), d2r = rotation_mahalanobis2(t, R_meas, Rcov);
  const bool manoeuvre = d2p > gate2 || d2r > gate2;
  if (manoeuvre && ++gated_ < cfg_.position.max_gated) return UpdateResult::Gated;
  gated_ = 0;
  const double dt = t - last_time();
  propagate(dt, R_, w_, P_);
  if (manoeuvre) {  // several in a row: the motion changed, not an outlier; trust the measurements again
    position_.inflate(1e4);
    P_ *= 1e4;
  }
  position_.update(t, X_RW.translation(), Pp);
  const Vec3 z = rotation_log(R_meas * R_.transpose());
  const Mat3 S = P_.block<3, 3>(0, 0) + Rcov;
  const Eigen::Matrix<double, 6, 3> K = P_.leftCols<3>() * S.ldlt().solve(Mat3::Identity());
  const Vec6 dx = K * z;
  R_ = rotation_exp(dx.head<3>()) * R_;
  w_ += dx.tail<3>();
  P_ = (P_ - K * P_.topRows<3>()).eval();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  return UpdateResult::Accepted;
}

std::optional<Transform> PoseFilter::predict(double t, Mat6* covariance) const {
  Mat3 Pp;
  const std::optional<Vec3> p = position_.predict(t, &Pp);
  if (!p || !have_) return std::nullopt;
  Mat3 R = R_;
  Vec3 w = w_;
  Mat66 P = P_;
  if (t > last_time()) propagate(t - last_time(), R, w, P);
  if (covariance) {
    covariance->setZero();
    covariance->block<3, 3>(0, 0) = Pp;
    covariance->block<3, 3>(3, 3) = P.block<3, 3>(0, 0);
  }
  Transform X = Transform::Identity();
  X.linear() = R;
  X.translation() = *p;
  return X;
}

std::optional<Vec6> PoseFilter::velocity() const {
  const std::optional<Vec3> v = position_.velocity();
  if (!v || !have_) return std::nullopt;
  Vec6 out;
  out << *v, w_;
  return out;
}

}  // namespace vgrip
