#include "vgrip/track/point_filter.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace vgrip {

PointFilter::PointFilter(const PointFilterConfig& cfg) : cfg_(cfg) {}

void PointFilter::reset() {
  have_ = false;
  x_.setZero();
  P_.setZero();
}

void PointFilter::propagate(double dt, Vec9& x, Mat9& P) const {
  // Per axis the state is (p, v, a); blocks of 3 axes. F and the discrete white-noise Q of the model.
  const double dt2 = dt * dt, dt3 = dt2 * dt, dt4 = dt3 * dt, dt5 = dt4 * dt;
  Eigen::Matrix3d f, q;
  const double s = cfg_.process_sigma * cfg_.process_sigma;
  if (cfg_.model == MotionModel::ConstantVelocity) {
    f << 1, dt, 0, 0, 1, 0, 0, 0, 0;
    q << dt3 / 3, dt2 / 2, 0, dt2 / 2, dt, 0, 0, 0, 0;
  } else {
    f << 1, dt, 0.5 * dt2, 0, 1, dt, 0, 0, 1;
    q << dt5 / 20, dt4 / 8, dt3 / 6, dt4 / 8, dt3 / 3, dt2 / 2, dt3 / 6, dt2 / 2, dt;
  }
  q *= s;
  Mat9 F = Mat9::Zero(), Q = Mat9::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      F.block<3, 3>(3 * i, 3 * j) = f(i, j) * Mat3::Identity();
      Q.block<3, 3>(3 * i, 3 * j) = q(i, j) * Mat3::Identity();
    }
  x = F * x;
  P = F * P * F.transpose() + Q;
}

namespace {
Mat3 measurement_cov(const PointFilterConfig& cfg, const Mat3* R) {
  if (!R || !R->allFinite()) return cfg.measurement_sigma * cfg.measurement_sigma * Mat3::Identity();
  return *R + cfg.min_measurement_sigma * cfg.min_measurement_sigma * Mat3::Identity();
}
}  // namespace

UpdateResult PointFilter::update(double t, const Vec3& p, const Mat3* Rm) {
  if (!std::isfinite(t) || !p.allFinite()) return UpdateResult::Invalid;
  const Mat3 Rcov = measurement_cov(cfg_, Rm);
  if (!have_ || t - t_ > cfg_.max_silence_s) {
    const bool dropped = have_;
    x_.setZero();
    x_.head<3>() = p;
    P_.setZero();
    P_.block<3, 3>(0, 0) = Rcov;
    P_.block<3, 3>(3, 3) = std::pow(cfg_.initial_velocity_sigma, 2) * Mat3::Identity();
    if (cfg_.model == MotionModel::ConstantAcceleration) P_.block<3, 3>(6, 6) = 4.0 * Mat3::Identity();
    have_ = true;
    gated_ = 0;
    t_ = t;
    return dropped ? UpdateResult::Dropped : UpdateResult::Accepted;  // Dropped: the old track ended, a new one began
  }
  if (t < t_) return UpdateResult::OutOfOrder;
  Vec9 x = x_;
  Mat9 P = P_;
  propagate(t - t_, x, P);
  const Vec3 innov = p - x.head<3>();
  Mat3 S = P.block<3, 3>(0, 0) + Rcov;
  const double d2 = innov.dot(S.ldlt().solve(innov));
  if (d2 > cfg_.gate_sigma * cfg_.gate_sigma) {
    if (++gated_ < cfg_.max_gated) return UpdateResult::Gated;  // an outlier: the state stays
    P *= 1e4;  // a manoeuvre (the belt sped up, the part was pushed): trust the measurements again
    S = P.block<3, 3>(0, 0) + Rcov;
  }
  gated_ = 0;
  const Eigen::LDLT<Mat3> Sl(S);
  const Eigen::Matrix<double, 9, 3> K = P.leftCols<3>() * Sl.solve(Mat3::Identity());
  x_ = x + K * innov;
  P_ = P - K * P.topRows<3>();
  t_ = t;
  return UpdateResult::Accepted;
}

std::optional<Vec3> PointFilter::predict(double t, Mat3* covariance) const {
  if (!have_ || !std::isfinite(t)) return std::nullopt;
  Vec9 x = x_;
  Mat9 P = P_;
  if (t > t_) propagate(t - t_, x, P);
  if (covariance) *covariance = P.block<3, 3>(0, 0);
  return Vec3(x.head<3>());
}

std::optional<Vec3> PointFilter::velocity() const {
  if (!have_) return std::nullopt;
  return Vec3(x_.segment<3>(3));
}

double PointFilter::mahalanobis2(double t, const Vec3& p, const Mat3* Rm) const {
  if (!have_ || !std::isfinite(t) || !p.allFinite() || t < t_) return std::numeric_limits<double>::infinity();
  Vec9 x = x_;
  Mat9 P = P_;
  propagate(t - t_, x, P);
  const Vec3 innov = p - x.head<3>();
  const Mat3 S = P.block<3, 3>(0, 0) + measurement_cov(cfg_, Rm);
  return innov.dot(S.ldlt().solve(innov));
}

bool PointFilter::active(double t) const { return have_ && t - t_ <= cfg_.max_silence_s; }

}  // namespace vgrip
