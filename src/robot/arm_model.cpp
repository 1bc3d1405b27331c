#include "vgrip/robot/arm_model.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/geometry/se3.hpp"
#include "vgrip/geometry/units.hpp"

namespace vgrip {

namespace {

Mat3 Rx(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 Ry(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 Rz(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

Transform make(const Mat3& R, const Vec3& p) {
  Transform X = Transform::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

// The flange's z axis is the forearm's x axis when the wrist is straight.
const Mat3& flange_offset() {
  static const Mat3 R = Ry(M_PI / 2);
  return R;
}
}  // namespace

const char* to_string(IkStatus s) {
  switch (s) {
    case IkStatus::Ok: return "ok";
    case IkStatus::OutOfReach: return "out of reach";
    case IkStatus::JointLimits: return "outside joint limits";
    case IkStatus::NoConvergence: return "no convergence";
    case IkStatus::InvalidInput: return "invalid input";
  }
  return "?";
}

JointLimits JointLimits::kr60_3() {
  // KUKA KR 60-3 data sheet (KR C2 generation): ranges A1 +-185, A2 -135..+35, A3 -120..+158,
  // A4 +-350, A5 +-119, A6 +-350 deg; speeds 128, 102, 128, 260, 245, 322 deg/s. Accelerations are not
  // published: 300 deg/s^2 on the main axes and 600 on the wrist are assumed.
  JointLimits l;
  l.lower << -185, -135, -120, -350, -119, -350;
  l.upper << 185, 35, 158, 350, 119, 350;
  l.max_velocity << 128, 102, 128, 260, 245, 322;
  l.max_acceleration << 300, 300, 300, 600, 600, 600;
  l.lower *= kDeg;
  l.upper *= kDeg;
  l.max_velocity *= kDeg;
  l.max_acceleration *= kDeg;
  return l;
}

bool JointLimits::within(const Joints& q, double tol) const {
  return q.allFinite() && (q.array() >= lower.array() - tol).all() && (q.array() <= upper.array() + tol).all();
}

std::string JointLimits::violation(const Joints& q, double tol) const {
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(q[i])) return "A" + std::to_string(i + 1) + " is not finite";
    if (q[i] < lower[i] - tol || q[i] > upper[i] + tol) {
      std::ostringstream os;
      os << "A" << i + 1 << " = " << q[i] / kDeg << " deg outside [" << lower[i] / kDeg << ", " << upper[i] / kDeg
         << "]";
      return os.str();
    }
  }
  return "";
}

ArmModel::ArmModel(ArmGeometry g, JointLimits lim) : g_(g), lim_(std::move(lim)) {}

Joints ArmModel::home() {
  Joints q;
  q << 0, -M_PI / 2, M_PI / 2, 0, 0, 0;
  return q;
}

std::array<Transform, 7> ArmModel::link_frames(const Joints& q) const {
  require_finite(q, "joint values");
  const Mat3 R1 = Rz(-q[0]);
  const Vec3 p2 = R1 * Vec3(g_.a1, 0, g_.d1);
  const Mat3 R2 = R1 * Ry(q[1]);
  const Vec3 elbow = p2 + R2 * Vec3(g_.a2, 0, 0);
  const Mat3 R3 = R1 * Ry(q[1] + q[2]);
  const Vec3 wrist = elbow + R3 * Vec3(g_.d4, 0, g_.a3);
  const Mat3 R4 = R3 * Rx(-q[3]);
  const Mat3 R5 = R4 * Ry(q[4]);
  const Mat3 RF = R5 * Rx(-q[5]) * flange_offset();
  return {make(R1, Vec3::Zero()), make(R2, p2), make(R3, elbow), make(R4, elbow + R3 * Vec3(0, 0, g_.a3)),
          make(R5, wrist), make(RF, wrist), make(RF, wrist + RF * Vec3(0, 0, g_.d6))};
}

Transform ArmModel::forward(const Joints& q) const { return link_frames(q)[6]; }

Eigen::Matrix<double, 6, 6> ArmModel::jacobian(const Joints& q) const {
  const auto f = link_frames(q);
  const Vec3 pF = f[6].translation();
  // Axis directions and a point on each axis, in the base frame.
  const Vec3 w[6] = {-Vec3::UnitZ(), f[1].linear() * Vec3::UnitY(), f[2].linear() * Vec3::UnitY(),
                     -(f[2].linear() * Vec3::UnitX()), f[3].linear() * Vec3::UnitY(), -(f[5].linear() * Vec3::UnitZ())};
  const Vec3 p[6] = {Vec3::Zero(), f[1].translation(), f[2].translation(), f[4].translation(), f[4].translation(),
                     f[4].translation()};
  Eigen::Matrix<double, 6, 6> J;
  for (int i = 0; i < 6; ++i) {
    J.block<3, 1>(0, i) = w[i].cross(pF - p[i]);
    J.block<3, 1>(3, i) = w[i];
  }
  return J;
}

namespace {

// Calls f(solution) for every analytic solution for X_RF, in a fixed order (each branch, then its A1/A4/A6
// twins), storing none: the inverse that TRACK runs every control cycle allocates nothing.
template <class F>
void for_each_solution(const ArmGeometry& g_, const JointLimits& lim_, const Transform& X_RF, F&& f) {
  if (!X_RF.matrix().allFinite() || !is_rotation(X_RF.linear(), 1e-6)) return;
  const Mat3& RF = X_RF.linear();
  const Vec3 pw = X_RF.translation() - g_.d6 * RF.col(2);
  const double rho = std::hypot(pw.x(), pw.y());
  const double phi = rho > 1e-12 ? std::atan2(pw.y(), pw.x()) : 0.0;  // on the A1 axis any A1 will do
  const double L3 = std::hypot(g_.d4, g_.a3), beta = std::atan2(g_.a3, g_.d4);
  // A1, A4 and A6 turn further than +-180 deg: every combination of their +-2 pi twins within range is
  // a solution too.
  const auto with_twins = [&](const IkSolution& s) {
    for (double k1 : {0.0, -2 * M_PI, 2 * M_PI})
      for (double k4 : {0.0, -2 * M_PI, 2 * M_PI})
        for (double k6 : {0.0, -2 * M_PI, 2 * M_PI}) {
          IkSolution t = s;
          t.q[0] += k1;
          t.q[3] += k4;
          t.q[5] += k6;
          const bool base = k1 == 0 && k4 == 0 && k6 == 0;
          bool in_range = true;
          for (int j : {0, 3, 5}) in_range = in_range && t.q[j] >= lim_.lower[j] && t.q[j] <= lim_.upper[j];
          if (base || in_range) f(t);
        }
  };
  for (int back = 0; back < 2; ++back) {
    const double q1 = wrap_angle(-phi + (back ? M_PI : 0.0));
    const double X = (back ? -rho : rho) - g_.a1, Y = -(pw.z() - g_.d1);
    const double c = (X * X + Y * Y - g_.a2 * g_.a2 - L3 * L3) / (2 * g_.a2 * L3);
    if (c > 1 + 1e-12 || c < -1 - 1e-12) continue;
    for (int down = 0; down < 2; ++down) {
      const double th = (down ? -1.0 : 1.0) * std::acos(std::clamp(c, -1.0, 1.0));
      const double q2 = std::atan2(Y, X) - std::atan2(L3 * std::sin(th), g_.a2 + L3 * std::cos(th));
      const double q3 = th + beta;
      const Mat3 R3 = Rz(-q1) * Ry(q2 + q3);
      const Mat3 M = R3.transpose() * RF * flange_offset().transpose();  // = Rx(-q4) Ry(q5) Rx(-q6)
      const double sb = std::hypot(M(1, 0), M(2, 0));
      for (int flip = 0; flip < 2; ++flip) {
        double a, b, cc;
        if (sb < 1e-12) {  // A5 = 0: only A4 + A6 is determined; put it all in A6
          a = 0;
          b = 0;
          cc = std::atan2(M(2, 1), M(1, 1));
          if (flip) continue;
        } else {
          b = std::atan2(sb, M(0, 0));
          a = std::atan2(M(1, 0), -M(2, 0));
          cc = std::atan2(M(0, 1), M(0, 2));
          if (flip) {
            b = -b;
            a += M_PI;
            cc += M_PI;
          }
        }
        IkSolution s;
        s.q << q1, wrap_angle(q2), wrap_angle(q3), wrap_angle(-a), b, wrap_angle(-cc);
        s.branch = {back == 1, down == 1, flip == 1};
        with_twins(s);
      }
    }
  }
}

}  // namespace

std::vector<IkSolution> ArmModel::inverse_all(const Transform& X_RF) const {
  std::vector<IkSolution> out;
  for_each_solution(g_, lim_, X_RF, [&](const IkSolution& s) { out.push_back(s); });
  return out;
}

IkResult ArmModel::inverse(const Transform& X_RF, const Joints& q_near) const {
  IkResult r;
  if (!X_RF.matrix().allFinite() || !is_rotation(X_RF.linear(), 1e-6) || !q_near.allFinite()) {
    r.message = "target or start joints are not finite, or the target is not rigid";
    return r;
  }
  const Joints w = (Joints() << 1, 1, 1, 0.5, 0.5, 0.5).finished();  // wrist motion is cheaper
  double best = INFINITY;
  std::optional<Joints> first;  // for the message when every solution is outside the limits
  for_each_solution(g_, lim_, X_RF, [&](const IkSolution& s) {
    if (!first) first = s.q;
    if (!lim_.within(s.q)) return;
    const double d = (w.array() * (s.q - q_near).array().abs()).sum();
    if (d < best) {
      best = d;
      r.q = s.q;
    }
  });
  if (!first) {
    r.status = IkStatus::OutOfReach;
    const Vec3 pw = X_RF.translation() - g_.d6 * X_RF.linear().col(2);
    std::ostringstream os;
    os << "wrist centre (" << pw.x() << ", " << pw.y() << ", " << pw.z() << ") m is out of the arm's reach";
    r.message = os.str();
    return r;
  }
  if (std::isfinite(best)) {
    r.status = IkStatus::Ok;
    r.wrist_singular = std::abs(r.q[4]) < 1e-6;
    if (r.wrist_singular) {  // keep A4 where it was and give A6 the rest, within its range
      const double sum = r.q[3] + r.q[5];
      r.q[3] = std::clamp(q_near[3], lim_.lower[3], lim_.upper[3]);
      r.q[5] = sum - r.q[3];
      for (double k : {-2 * M_PI, 2 * M_PI})
        if (r.q[5] < lim_.lower[5] || r.q[5] > lim_.upper[5]) r.q[5] += k;
    }
    if ((forward(r.q).matrix() - X_RF.matrix()).cwiseAbs().maxCoeff() < 1e-9 && lim_.within(r.q)) return r;
    return inverse_dls(X_RF, r.q);
  }
  // No analytic branch within limits: a damped least-squares search from the current joints may still find
  // one that a limit-free branch twin missed; otherwise report the limits.
  IkResult d = inverse_dls(X_RF, q_near);
  if (d.ok()) return d;
  r.status = IkStatus::JointLimits;
  r.message = "every solution violates a joint limit (e.g. " + lim_.violation(*first) + ")";
  return r;
}

IkResult ArmModel::inverse_dls(const Transform& X_RF, const Joints& q0, int iterations) const {
  IkResult r;
  Joints q = q0;
  for (int i = 0; i < 6; ++i) q[i] = std::clamp(q[i], lim_.lower[i], lim_.upper[i]);
  const double lambda = 0.01;
  for (int it = 0; it < iterations; ++it) {
    const Transform X = forward(q);
    Vec6 e;
    e.head<3>() = X_RF.translation() - X.translation();
    e.tail<3>() = rotation_log(X_RF.linear() * X.linear().transpose());
    if (e.head<3>().norm() < 1e-10 && e.tail<3>().norm() < 1e-10) {
      r.status = IkStatus::Ok;
      r.q = q;
      r.wrist_singular = std::abs(q[4]) < 1e-6;
      return r;
    }
    const Eigen::Matrix<double, 6, 6> J = jacobian(q);
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
    Joints dq = J.transpose() * A.ldlt().solve(e);
    const double n = dq.norm();
    if (n > 0.2) dq *= 0.2 / n;  // small steps keep the linearisation honest
    q += dq;
    for (int i = 0; i < 6; ++i) q[i] = std::clamp(q[i], lim_.lower[i], lim_.upper[i]);
  }
  r.status = IkStatus::NoConvergence;
  r.q = q;
  r.message = "damped least squares did not reach the target within joint limits";
  return r;
}

}  // namespace vgrip
