#include "vgrip/robot/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "vgrip/geometry/rotation.hpp"

namespace vgrip {

Trapezoid Trapezoid::fastest(double distance, double v_max, double a_max) {
  if (!(distance >= 0) || !(v_max > 0) || !(a_max > 0))
    throw std::invalid_argument("trapezoid: need distance >= 0 and positive limits");
  Trapezoid p;
  p.distance = distance;
  p.a = a_max;
  if (distance == 0) return p;
  if (distance >= v_max * v_max / a_max) {  // reaches cruise speed
    p.v = v_max;
    p.t_acc = v_max / a_max;
    p.t_total = p.t_acc + distance / v_max;
  } else {  // triangle
    p.t_acc = std::sqrt(distance / a_max);
    p.v = a_max * p.t_acc;
    p.t_total = 2 * p.t_acc;
  }
  return p;
}

Trapezoid Trapezoid::timed(double distance, double t_total, double t_acc) {
  Trapezoid p;
  p.distance = distance;
  p.t_total = t_total;
  p.t_acc = t_acc;
  if (distance == 0 || t_total <= 0) return p;
  p.v = distance / (t_total - t_acc);
  p.a = p.v / t_acc;
  return p;
}

double Trapezoid::position(double t) const {
  if (distance == 0 || t <= 0) return 0;
  if (t >= t_total) return distance;
  if (t < t_acc) return 0.5 * a * t * t;
  if (t <= t_total - t_acc) return 0.5 * a * t_acc * t_acc + v * (t - t_acc);
  const double r = t_total - t;
  return distance - 0.5 * a * r * r;
}

double Trapezoid::velocity(double t) const {
  if (distance == 0 || t <= 0 || t >= t_total) return 0;
  if (t < t_acc) return a * t;
  if (t <= t_total - t_acc) return v;
  return a * (t_total - t);
}

PtpProfile::PtpProfile(const Joints& q0, const Joints& q1, const JointLimits& lim, double speed_fraction)
    : q0_(q0) {
  if (!(speed_fraction > 0 && speed_fraction <= 1)) throw std::invalid_argument("PTP: speed fraction must be in (0, 1]");
  if (!q0.allFinite() || !q1.allFinite()) throw std::invalid_argument("PTP: joint values are not finite");
  const Joints d = q1 - q0;
  for (int i = 0; i < 6; ++i) {
    dist_[i] = std::abs(d[i]);
    dir_[i] = d[i] < 0 ? -1.0 : 1.0;
  }
  // The slowest joint's own fastest profile sets the duration; every joint then shares its times, and the
  // times are stretched until no joint exceeds its own speed or acceleration.
  for (int i = 0; i < 6; ++i) {
    const Trapezoid p = Trapezoid::fastest(dist_[i], lim.max_velocity[i] * speed_fraction, lim.max_acceleration[i] * speed_fraction);
    if (p.t_total > t_total_) {
      t_total_ = p.t_total;
      t_acc_ = p.t_acc;
    }
  }
  if (t_total_ == 0) return;
  for (int iter = 0; iter < 200; ++iter) {
    bool fits = true;
    for (int i = 0; i < 6 && fits; ++i) {
      const Trapezoid p = Trapezoid::timed(dist_[i], t_total_, t_acc_);
      fits = p.v <= lim.max_velocity[i] * speed_fraction * (1 + 1e-9) && p.a <= lim.max_acceleration[i] * speed_fraction * (1 + 1e-9);
    }
    if (fits) break;
    t_total_ *= 1.01;
    t_acc_ = std::min(t_acc_ * 1.01, 0.5 * t_total_);
  }
}

JointSample PtpProfile::at(double t) const {
  JointSample s;
  for (int i = 0; i < 6; ++i) {
    const Trapezoid p = Trapezoid::timed(dist_[i], t_total_, t_acc_);
    s.q[i] = q0_[i] + dir_[i] * p.position(t);
    s.qd[i] = dir_[i] * p.velocity(t);
  }
  return s;
}

LinProfile::LinProfile(const Transform& X0, const Transform& X1, const LinLimits& lim) : X0_(X0), X1_(X1) {
  const double L = (X1.translation() - X0.translation()).norm();
  const double th = rotation_distance(X0.linear(), X1.linear());
  // Path parameter s in [0, 1]: its speed and acceleration limits are the tighter of the linear and the
  // angular ones.
  double vs = INFINITY, as = INFINITY;
  if (L > 0) vs = std::min(vs, lim.v / L), as = std::min(as, lim.a / L);
  if (th > 0) vs = std::min(vs, lim.w / th), as = std::min(as, lim.alpha / th);
  s_ = (L > 0 || th > 0) ? Trapezoid::fastest(1.0, vs, as) : Trapezoid{};
}

Transform LinProfile::at(double t) const {
  if (s_.t_total == 0) return X1_;
  const double s = s_.position(t);
  Transform X = Transform::Identity();
  X.linear() = rotation_from_quat(slerp(quat_from_rotation(X0_.linear()), quat_from_rotation(X1_.linear()), s));
  X.translation() = (1 - s) * X0_.translation() + s * X1_.translation();
  return X;
}

const char* to_string(MotionStatus s) {
  switch (s) {
    case MotionStatus::NotRun: return "not run";
    case MotionStatus::Ok: return "ok";
    case MotionStatus::Unreachable: return "unreachable";
    case MotionStatus::JointSpeed: return "joint speed";
  }
  return "?";
}

LinJointPath lin_joint_path(const ArmModel& arm, const Joints& q0, const Transform& X_RF1, const LinLimits& lim, double dt) {
  LinJointPath out;
  out.dt = dt;
  const LinProfile prof(arm.forward(q0), X_RF1, lim);
  Joints q = q0;
  out.q.push_back(q);
  const int n = static_cast<int>(std::ceil(prof.duration() / dt));
  for (int k = 1; k <= n; ++k) {
    const double t = std::min(k * dt, prof.duration());
    const IkResult r = arm.inverse(prof.at(t), q);
    if (!r.ok()) {
      out.status = MotionStatus::Unreachable;
      out.message = "LIN sample at t = " + std::to_string(t) + " s: " + to_string(r.status) + " " + r.message;
      return out;
    }
    for (int i = 0; i < 6; ++i)
      if (std::abs(r.q[i] - q[i]) > arm.limits().max_velocity[i] * dt * 1.0001) {
        out.status = MotionStatus::JointSpeed;
        out.message = "LIN at t = " + std::to_string(t) + " s needs A" + std::to_string(i + 1) +
                      " faster than its limit (a singularity on the line?)";
        return out;
      }
    q = r.q;
    out.q.push_back(q);
  }
  out.status = MotionStatus::Ok;
  return out;
}

TrackStep track_step(const ArmModel& arm, const Joints& q, const Transform& X_target, const LinLimits& lim, double dt,
                     const Vec6& feed_forward) {
  TrackStep out;
  const Transform X = arm.forward(q);
  // Speed toward the target: proportional, within what can still brake to rest on it, within the limit.
  const auto correction = [&](const Vec3& e, double v_max, double a_max) -> Vec3 {
    const double d = e.norm();
    if (d == 0) return Vec3::Zero();
    const double speed = std::min({kTrackGain * d, std::sqrt(2.0 * a_max * d), v_max, d / dt});
    return e * (speed / d);
  };
  const auto capped = [](const Vec3& v, double v_max) -> Vec3 {
    const double n = v.norm();
    return n > v_max ? Vec3(v * (v_max / n)) : v;
  };
  const Vec3 dp = X_target.translation() - X.translation();
  const Vec3 dw = rotation_log(X_target.linear() * X.linear().transpose());
  const Vec3 v = capped(feed_forward.head<3>() + correction(dp, lim.v, lim.a), lim.v);
  const Vec3 w = capped(feed_forward.tail<3>() + correction(dw, lim.w, lim.alpha), lim.w);
  Transform next = Transform::Identity();
  next.translation() = X.translation() + v * dt;
  next.linear() = rotation_exp(w * dt) * X.linear();
  const IkResult r = arm.inverse(next, q);
  if (!r.ok()) {
    out.q = q;
    out.status = MotionStatus::Unreachable;
    out.message = std::string("TRACK target step: ") + to_string(r.status) + " " + r.message;
    return out;
  }
  out.q = r.q;
  for (int i = 0; i < 6; ++i) {  // never faster than a joint allows, even near a singularity
    const double m = arm.limits().max_velocity[i] * dt;
    out.q[i] = q[i] + std::clamp(r.q[i] - q[i], -m, m);
  }
  out.status = MotionStatus::Ok;
  return out;
}

}  // namespace vgrip
