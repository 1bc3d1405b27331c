#include "vgrip/calib/hand_eye.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/geometry/units.hpp"

namespace vgrip {

const char* to_string(HandEyeMethod m) {
  switch (m) {
    case HandEyeMethod::Tsai: return "tsai";
    case HandEyeMethod::Park: return "park";
    case HandEyeMethod::Daniilidis: return "daniilidis";
  }
  return "?";
}

const char* to_string(CalibStatus s) {
  switch (s) {
    case CalibStatus::NotRun: return "not run";
    case CalibStatus::Ok: return "ok";
    case CalibStatus::InsufficientData: return "insufficient data";
    case CalibStatus::InvalidInput: return "invalid input";
    case CalibStatus::Degenerate: return "degenerate";
    case CalibStatus::InvalidOptions: return "invalid options";
    case CalibStatus::SolverFailed: return "solver failed";
  }
  return "?";
}

HandEyeMethod hand_eye_method_from_string(const std::string& s) {
  if (s == "tsai") return HandEyeMethod::Tsai;
  if (s == "park") return HandEyeMethod::Park;
  if (s == "daniilidis") return HandEyeMethod::Daniilidis;
  throw std::invalid_argument("unknown hand-eye method \"" + s + "\" (tsai, park, daniilidis)");
}

namespace {


struct Pair {
  Transform A, B;  // A X = X B
};

// A_ij = X_FiFj (flange motion), B_ij = X_CiCj = X_CiT X_CjT^-1 (camera motion): X_FiFj X_FC = X_FC X_CiCj.
// Eye-to-hand uses X_FR in place of X_RF, and X becomes X_RC.
std::vector<Pair> make_pairs(const std::vector<HandEyeStation>& st, const HandEyeOptions& opt) {
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < st.size(); ++i)
    for (std::size_t j = i + 1; j < st.size(); ++j) {
      const Transform Ri = opt.eye_to_hand ? st[i].X_RF.inverse() : st[i].X_RF;
      const Transform Rj = opt.eye_to_hand ? st[j].X_RF.inverse() : st[j].X_RF;
      Pair p{Ri.inverse() * Rj, st[i].X_CT * st[j].X_CT.inverse()};
      if (rotation_log(p.A.linear()).norm() < opt.min_pair_rotation_deg * kDeg) continue;
      pairs.push_back(p);
    }
  return pairs;
}

// (R_A - I) t = R t_B - t_A stacked over pairs, least squares. (The chapter's printed system for
// this step is garbled — it multiplies K by a column of vectors; this is the standard form.)
Vec3 solve_translation(const std::vector<Pair>& pairs, const Mat3& R) {
  Eigen::MatrixXd M(3 * pairs.size(), 3);
  Eigen::VectorXd b(3 * pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    M.block<3, 3>(3 * k, 0) = pairs[k].A.linear() - Mat3::Identity();
    b.segment<3>(3 * k) = R * pairs[k].B.translation() - pairs[k].A.translation();
  }
  return M.colPivHouseholderQr().solve(b);
}

Mat3 park_rotation(const std::vector<Pair>& pairs);

// The quaternion of B_k with its sign matched to A_k's through a first rotation estimate qx0:
// near 180 deg the sign of a rotation's quaternion (the direction of its axis) is decided by noise,
// and methods that combine A and B linearly break when the two are picked inconsistently.
Quaternion matched_quat_B(const Pair& p, const Quaternion& qa, const Quaternion& qx0) {
  Quaternion qb = quat_from_rotation(p.B.linear());
  if ((qx0 * qb * qx0.conjugate()).dot(qa) < 0) qb = {-qb.w, -qb.x, -qb.y, -qb.z};
  return qb;
}

Mat3 tsai_rotation(const std::vector<Pair>& pairs) {
  // Tsai & Lenz 1989: modified Rodrigues vectors P = 2 sin(theta/2) n = 2 q_vec;
  // skew(P_A + P_B) P' = P_B - P_A, then P = 2 P' / sqrt(1 + |P'|^2). Signs of q_B are matched to q_A
  // (matched_quat_B), which OpenCV 4.6's Tsai does not do: its errors on pairs near 180 deg come from that.
  const Quaternion qx0 = quat_from_rotation(park_rotation(pairs));
  Eigen::MatrixXd M(3 * pairs.size(), 3);
  Eigen::VectorXd b(3 * pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const Quaternion qa = quat_from_rotation(pairs[k].A.linear());
    const Vec3 pa = 2.0 * qa.vec(), pb = 2.0 * matched_quat_B(pairs[k], qa, qx0).vec();
    M.block<3, 3>(3 * k, 0) = skew(pa + pb);
    b.segment<3>(3 * k) = pb - pa;
  }
  const Vec3 pp = M.colPivHouseholderQr().solve(b);
  const Vec3 p = 2.0 * pp / std::sqrt(1.0 + pp.squaredNorm());
  const double n2 = p.squaredNorm();
  const Mat3 R = (1.0 - 0.5 * n2) * Mat3::Identity() + 0.5 * (p * p.transpose() + std::sqrt(std::max(0.0, 4.0 - n2)) * skew(p));
  return nearest_rotation(R);
}

Mat3 park_rotation(const std::vector<Pair>& pairs) {
  // Park & Martin 1994: alpha = log R_A = R_X beta, beta = log R_B; M = sum beta alpha^T and
  // R_X = (M^T M)^(-1/2) M^T. The polar factor is computed by SVD, which is the same matrix when M
  // has full rank and stays correct (det +1) when the axes span only a plane.
  Mat3 M = Mat3::Zero();
  for (const Pair& p : pairs) M += rotation_log(p.B.linear()) * rotation_log(p.A.linear()).transpose();
  return nearest_rotation(M.transpose());
}

Transform daniilidis(const std::vector<Pair>& pairs) {
  // Daniilidis 1998: unit dual quaternions a, b of A, B; the screw congruence gives per pair a 6x8
  // linear system T (q, q') = 0; the solution lies in the span of the two smallest right singular
  // vectors, fixed by |q| = 1 and q . q' = 0. Quaternion signs: matched_quat_B, through Park-Martin's
  // rotation, which avoids the sign errors of OpenCV 4.6's implementation.
  const Quaternion qx0 = quat_from_rotation(park_rotation(pairs));
  Eigen::MatrixXd T(6 * pairs.size(), 8);
  T.setZero();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const Quaternion qa = quat_from_rotation(pairs[k].A.linear());
    const Quaternion qb = matched_quat_B(pairs[k], qa, qx0);
    const Vec3 ta = pairs[k].A.translation(), tb = pairs[k].B.translation();
    const Quaternion da = Quaternion{0, ta.x(), ta.y(), ta.z()} * qa, db = Quaternion{0, tb.x(), tb.y(), tb.z()} * qb;
    const Vec3 a = qa.vec(), b = qb.vec(), ad = 0.5 * da.vec(), bd = 0.5 * db.vec();
    T.block<3, 1>(6 * k, 0) = a - b;
    T.block<3, 3>(6 * k, 1) = skew(a + b);
    T.block<3, 1>(6 * k + 3, 0) = ad - bd;
    T.block<3, 3>(6 * k + 3, 1) = skew(ad + bd);
    T.block<3, 1>(6 * k + 3, 4) = a - b;
    T.block<3, 3>(6 * k + 3, 5) = skew(a + b);
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(T, Eigen::ComputeFullV);
  const Eigen::VectorXd v1 = svd.matrixV().col(6), v2 = svd.matrixV().col(7);
  const Eigen::Vector4d u1 = v1.head<4>(), w1 = v1.tail<4>(), u2 = v2.head<4>(), w2 = v2.tail<4>();
  // s = l1 / l2 solves s^2 u1.w1 + s (u1.w2 + u2.w1) + u2.w2 = 0.
  const double a = u1.dot(w1), b = u1.dot(w2) + u2.dot(w1), c = u2.dot(w2);
  auto norm_at = [&](double s) { return s * s * u1.dot(u1) + 2 * s * u1.dot(u2) + u2.dot(u2); };
  double l1, l2;
  if (std::abs(a) < 1e-15) {  // degenerate quadratic: the solution is u1 itself (l2 = 0) or linear in s
    if (std::abs(b) < 1e-15) {
      l1 = 1.0 / u1.norm();
      l2 = 0;
    } else {
      const double s = -c / b;
      l2 = 1.0 / std::sqrt(norm_at(s));
      l1 = s * l2;
    }
  } else {
    const double disc = std::sqrt(std::max(0.0, b * b - 4 * a * c));
    const double s1 = (-b + disc) / (2 * a), s2 = (-b - disc) / (2 * a);
    const double s = norm_at(s1) > norm_at(s2) ? s1 : s2;
    l2 = 1.0 / std::sqrt(norm_at(s));
    l1 = s * l2;
  }
  const Eigen::Vector4d q = l1 * u1 + l2 * u2, qd = l1 * w1 + l2 * w2;
  const Quaternion Q{q[0], q[1], q[2], q[3]}, QD{qd[0], qd[1], qd[2], qd[3]};
  const Quaternion tq = QD * Q.conjugate();  // t = 2 q' q*
  Transform X = Transform::Identity();
  X.linear() = rotation_from_quat(Q);
  X.translation() = 2.0 * tq.vec();
  return X;
}

}  // namespace

StationDiversity station_diversity(const std::vector<Transform>& X_RF, double min_axis_deg) {
  StationDiversity d;
  d.stations = static_cast<int>(X_RF.size());
  Mat3 S = Mat3::Zero();
  for (std::size_t i = 0; i < X_RF.size(); ++i)
    for (std::size_t j = i + 1; j < X_RF.size(); ++j) {
      const Vec3 w = rotation_log((X_RF[i].inverse() * X_RF[j]).linear());
      S += w * w.transpose();
      ++d.pairs_used;
    }
  if (d.pairs_used > 0) S /= d.pairs_used;
  Eigen::SelfAdjointEigenSolver<Mat3> es(S);
  d.axes = es.eigenvectors();
  for (int k = 0; k < 3; ++k) d.axis_strength_deg[k] = std::sqrt(std::max(0.0, es.eigenvalues()[k])) / kDeg;
  d.adequate = d.stations >= 3 && d.axis_strength_deg[1] >= min_axis_deg;
  std::ostringstream os;
  os.precision(3);
  if (d.stations < 3) {
    os << "need at least 3 stations, have " << d.stations;
  } else {
    for (int k = 0; k < 2; ++k) {
      if (d.axis_strength_deg[k] >= min_axis_deg) continue;
      const Vec3 a = d.axes.col(k);
      os << (os.tellp() > 0 ? "; " : "") << "rotations about flange axis [" << a.x() << " " << a.y() << " " << a.z()
         << "] reach only " << d.axis_strength_deg[k] << " deg RMS: add " << (k == 0 ? 2 : 3)
         << " stations turned +-" << std::max(15.0, 2 * min_axis_deg) << " deg about it";
    }
    if (os.tellp() == 0) os << "stations excite all three rotation axes";
  }
  d.advice = os.str();
  return d;
}

HandEyeResult solve_hand_eye(const std::vector<HandEyeStation>& stations, HandEyeMethod method,
                             const HandEyeOptions& opt) {
  HandEyeResult res;
  if (stations.size() < 3) {
    res.status = CalibStatus::InsufficientData;
    res.message = "need at least 3 stations, got " + std::to_string(stations.size());
    return res;
  }
  for (std::size_t i = 0; i < stations.size(); ++i) {
    const auto& s = stations[i];
    if (!s.X_RF.matrix().allFinite() || !s.X_CT.matrix().allFinite() || !is_rotation(s.X_RF.linear(), 1e-6) ||
        !is_rotation(s.X_CT.linear(), 1e-6)) {
      res.status = CalibStatus::InvalidInput;
      res.message = "station " + std::to_string(i) + ": pose is not finite or not rigid";
      return res;
    }
  }
  const std::vector<Pair> pairs = make_pairs(stations, opt);
  std::vector<Transform> robot;
  for (const auto& s : stations) robot.push_back(opt.eye_to_hand ? s.X_RF.inverse() : s.X_RF);
  const StationDiversity div = station_diversity(robot, 0.5);
  if (pairs.size() < 2 || div.axis_strength_deg[1] < 0.5) {
    res.status = CalibStatus::Degenerate;
    res.message = "station motions do not rotate about two non-parallel axes (" + div.advice + ")";
    return res;
  }
  if (method == HandEyeMethod::Daniilidis) {
    res.X = daniilidis(pairs);
  } else {
    const Mat3 R = method == HandEyeMethod::Tsai ? tsai_rotation(pairs) : park_rotation(pairs);
    res.X = Transform::Identity();
    res.X.linear() = R;
    res.X.translation() = solve_translation(pairs, R);
  }
  if (!res.X.matrix().allFinite()) {
    res.status = CalibStatus::SolverFailed;
    res.message = std::string(to_string(method)) + " produced a non-finite result";
    return res;
  }
  double sr = 0, st = 0;
  for (const Pair& p : pairs) {
    const Transform L = p.A * res.X, Rr = res.X * p.B;
    sr += std::pow(rotation_distance(L.linear(), Rr.linear()), 2);
    st += (L.translation() - Rr.translation()).squaredNorm();
  }
  res.rot_residual_deg = std::sqrt(sr / pairs.size()) / kDeg;
  res.trans_residual_mm = std::sqrt(st / pairs.size()) * 1e3;
  res.status = CalibStatus::Ok;
  return res;
}

}  // namespace vgrip
