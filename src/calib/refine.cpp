// vgrip's least-squares refinement of a rig calibration: one Ceres bundle over every corner, with each
// station's flange correction weighed by noises estimated from the data (variance components).
#include "vgrip/calib/refine.hpp"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "ceres_pose.hpp"

#include <algorithm>
#include <cmath>

#include "vgrip/camera/projection.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/geometry/units.hpp"

namespace vgrip {

namespace {

using calib_detail::from_params;
using calib_detail::to_params;

// One corner in one view: p_C = X_hand^-1 * G_k^-1 * X_target * p_T, with the station's robot pose
// corrected by C = (R(w), v) on the flange side: G_k = X_RF C (eye-in-hand) or (X_RF C)^-1 (eye-to-hand).
struct CornerCost {
  Intrinsics K;
  Distortion D;
  Vec3 p_T;
  Vec2 uv;
  Mat3 R_RF;
  Vec3 t_RF;
  bool eye_to_hand;

  template <typename T>
  bool operator()(const T* hand, const T* target, const T* corr, T* res) const {
    T pt[3] = {T(p_T.x()), T(p_T.y()), T(p_T.z())}, q[3], s[3];
    ceres::AngleAxisRotatePoint(target, pt, q);
    for (int i = 0; i < 3; ++i) q[i] += target[3 + i];
    if (!eye_to_hand) {
      T d[3];  // X_RF^-1 q
      for (int i = 0; i < 3; ++i) d[i] = q[i] - T(t_RF[i]);
      for (int i = 0; i < 3; ++i) s[i] = T(R_RF(0, i)) * d[0] + T(R_RF(1, i)) * d[1] + T(R_RF(2, i)) * d[2];
      calib_detail::inverse_transform_point(corr, s, q);  // C^-1
    } else {
      ceres::AngleAxisRotatePoint(corr, q, s);  // C
      for (int i = 0; i < 3; ++i) s[i] += corr[3 + i];
      for (int i = 0; i < 3; ++i)
        q[i] = T(R_RF(i, 0)) * s[0] + T(R_RF(i, 1)) * s[1] + T(R_RF(i, 2)) * s[2] + T(t_RF[i]);
    }
    T p_C[3];
    calib_detail::inverse_transform_point(hand, q, p_C);
    return calib_detail::reprojection_residual(K, D, p_C, uv, res);
  }
};

// A station's correction against its prior, in the reprojection residuals' units: (c / sigma) times
// the pixel noise, so that both weigh as their noises say. The noises are read at every evaluation
// (refine_lsq estimates them between solves).
struct RobotPrior {
  const double* sigma_rad;  ///< the robot's rotation noise, per axis
  const double* sigma_m;    ///< its translation noise, per axis
  const double* pixel_sigma;
  template <typename T>
  bool operator()(const T* c, T* r) const {
    for (int i = 0; i < 3; ++i) {
      r[i] = c[i] * T(*pixel_sigma / *sigma_rad);
      r[3 + i] = c[3 + i] * T(*pixel_sigma / *sigma_m);
    }
    return true;
  }
};

}  // namespace

namespace {

// The bundle over every corner of every view: the hand-eye frames, the target and (with robot priors)
// each station's flange correction as parameter blocks; the corner residuals Huber-weighted.
class LsqBundle {
 public:
  LsqBundle(const CalibDataset& d, const RigCalibration& init, const LsqOptions& opt)
      : d_(d), init_(init), opt_(opt), corners_(d.target.corners()), corr_(d.stations.size(), std::array<double, 6>{0, 0, 0, 0, 0, 0}),
        given_robot_(opt.robot_sigma_mm > 0 && opt.robot_sigma_deg > 0), priors_(given_robot_ || opt.estimate_robot_noise),
        pixel_sigma_(opt.pixel_sigma > 0 ? opt.pixel_sigma : 0.5),
        sigma_rad_(given_robot_ ? opt.robot_sigma_deg * kDeg : 0.05 * kDeg),
        sigma_m_(given_robot_ ? opt.robot_sigma_mm * 1e-3 : 0.5e-3) {
    for (const auto& [name, X] : init.X_hand) to_params(X, hand_[name].data());
    to_params(init.X_target, target_.data());
    for (std::size_t k = 0; k < d.stations.size(); ++k) add_station(k);
    so_.linear_solver_type = ceres::DENSE_SCHUR;
    so_.max_num_iterations = opt.max_iterations;
    so_.function_tolerance = 1e-12;
    so_.parameter_tolerance = 1e-12;
    so_.num_threads = 1;
    so_.logging_type = ceres::SILENT;
  }
  int residuals() const { return static_cast<int>(corner_blocks_.size()); }

  /// Solves; with priors, estimates the noises not given from the residuals (variance components).
  void solve(LsqResult& out) {
    if (priors_ && !(given_robot_ && opt_.pixel_sigma > 0)) {
      if (!solve_estimating_noise(out)) return;
    } else {
      ceres::Solve(so_, &problem_, &summary_);  // no priors, or every noise given
    }
    out.iterations = iterations_ + static_cast<int>(summary_.iterations.size());
    if (priors_) {
      out.pixel_sigma = pixel_sigma_;
      out.robot_sigma_mm = sigma_m_ * 1e3;
      out.robot_sigma_deg = sigma_rad_ / kDeg;
    }
    if (!summary_.IsSolutionUsable()) {
      out.status = CalibStatus::SolverFailed;
      out.message = "Ceres: " + summary_.message;
      return;
    }
    for (auto& [name, p] : hand_) out.calib.X_hand[name] = from_params(p.data());
    out.calib.X_target = from_params(target_.data());
    out.status = CalibStatus::Ok;
  }

 private:
  void add_station(std::size_t k) {
    const std::vector<Vec3>& corners = corners_;
    const CalibStation& s = d_.stations[k];
    bool used = false;
    for (const auto& [name, px] : s.pixels) {
      if (!hand_.count(name)) continue;
      const PinholeCamera& cam = d_.cameras.at(name);
      for (std::size_t i = 0; i < corners.size(); ++i) {
        auto* cost = new ceres::AutoDiffCostFunction<CornerCost, 2, 6, 6, 6>(new CornerCost{
            cam.intr, cam.dist, corners[i], px[i], s.X_RF.linear(), s.X_RF.translation(), init_.eye_to_hand});
        corner_blocks_.push_back(problem_.AddResidualBlock(cost, new ceres::HuberLoss(opt_.huber_px), hand_[name].data(),
                                                           target_.data(), corr_[k].data()));
        used = true;
      }
    }
    if (!used) return;
    if (priors_) {
      prior_blocks_.push_back(problem_.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RobotPrior, 6, 6>(new RobotPrior{&sigma_rad_, &sigma_m_, &pixel_sigma_}), nullptr,
          corr_[k].data()));
    } else {
      problem_.SetParameterBlockConstant(corr_[k].data());
    }
  }

  // Variance components (Foerstner): each group's weighted square sum over its redundancy, the share of
  // its observations that the parameters do not absorb (the hat matrix's diagonal). Groups: the corners
  // (px per axis), the stations' rotation corrections and their translation corrections, as pseudo-
  // observations of zero. Returns false where the Jacobian cannot be had.
  struct Components {
    double pixel_sigma, sigma_rad, sigma_m;
  };
  bool variance_components(Components& c) {
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = corner_blocks_;
    eo.residual_blocks.insert(eo.residual_blocks.end(), prior_blocks_.begin(), prior_blocks_.end());
    std::vector<double> r;
    ceres::CRSMatrix crs;
    if (!problem_.Evaluate(eo, nullptr, &r, nullptr, &crs)) return false;
    const Eigen::MatrixXd J = calib_detail::dense(crs);
    // Residuals are in px; whitened by the pixel noise every row has unit variance.
    const Eigen::MatrixXd N = J.transpose() * J;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(N);
    if (ldlt.info() != Eigen::Success) return false;
    const Eigen::MatrixXd NiJt = ldlt.solve(J.transpose());
    const int n_px = 2 * static_cast<int>(corner_blocks_.size());
    double ss[3] = {0, 0, 0}, red[3] = {0, 0, 0};
    for (int i = 0; i < crs.num_rows; ++i) {
      const double h = J.row(i).dot(NiJt.col(i));
      const int g = i < n_px ? 0 : ((i - n_px) % 6 < 3 ? 1 : 2);
      ss[g] += r[i] * r[i];
      red[g] += 1 - h;
    }
    // A prior row is c * pixel_sigma / sigma: back to the correction c itself.
    ss[1] *= std::pow(sigma_rad_ / pixel_sigma_, 2);
    ss[2] *= std::pow(sigma_m_ / pixel_sigma_, 2);
    const double n[3] = {static_cast<double>(n_px), 3.0 * prior_blocks_.size(), 3.0 * prior_blocks_.size()};
    double s[3];
    for (int g = 0; g < 3; ++g) s[g] = std::sqrt(ss[g] / std::max(red[g], 1e-3 * n[g]));
    c = {std::max(s[0], kPixelSigmaFloor), std::max(s[1], opt_.robot_sigma_floor_deg * kDeg),
         std::max(s[2], opt_.robot_sigma_floor_mm * 1e-3)};
    return true;
  }

  // First the robot as recorded: its residuals hold pixel and robot noise, an upper bound on the pixel
  // noise. Then solve and re-estimate the noises not given, each solve starting where the last ended,
  // until each changes by less than 2 %.
  bool solve_estimating_noise(LsqResult& out) {
    const int pose_params = 6 * static_cast<int>(hand_.size()) + 6;
    for (auto& c : corr_)
      if (problem_.HasParameterBlock(c.data())) problem_.SetParameterBlockConstant(c.data());
    ceres::Solve(so_, &problem_, &summary_);
    if (!summary_.IsSolutionUsable()) {
      out.status = CalibStatus::SolverFailed;
      out.message = "Ceres: " + summary_.message;
      return false;
    }
    iterations_ += static_cast<int>(summary_.iterations.size());
    if (opt_.pixel_sigma <= 0) pixel_sigma_ = std::max(kPixelSigmaFloor, residual_sigma(pose_params));
    for (auto& c : corr_)
      if (problem_.HasParameterBlock(c.data())) problem_.SetParameterBlockVariable(c.data());
    for (int round = 0;; ++round) {
      ceres::Solve(so_, &problem_, &summary_);
      if (!summary_.IsSolutionUsable() || round + 1 == opt_.max_noise_rounds) break;
      iterations_ += static_cast<int>(summary_.iterations.size());
      Components c{};
      if (!variance_components(c)) break;
      if (opt_.pixel_sigma > 0) c.pixel_sigma = pixel_sigma_;
      if (given_robot_) c.sigma_rad = sigma_rad_, c.sigma_m = sigma_m_;
      const bool settled = std::abs(c.pixel_sigma - pixel_sigma_) < 0.02 * pixel_sigma_ &&
                           std::abs(c.sigma_rad - sigma_rad_) < 0.02 * sigma_rad_ && std::abs(c.sigma_m - sigma_m_) < 0.02 * sigma_m_;
      pixel_sigma_ = c.pixel_sigma, sigma_rad_ = c.sigma_rad, sigma_m_ = c.sigma_m;
      ++out.noise_rounds;
      if (settled) {
        ceres::Solve(so_, &problem_, &summary_);  // with the noises that settled
        break;
      }
    }
    return true;
  }

  // The corners' noise per axis from the residuals, with the degrees of freedom the fit took.
  double residual_sigma(int params) {
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = corner_blocks_;
    eo.apply_loss_function = false;
    std::vector<double> r;
    problem_.Evaluate(eo, nullptr, &r, nullptr, nullptr);
    double ss = 0;
    for (double v : r) ss += v * v;
    return std::sqrt(ss / std::max<double>(1, static_cast<double>(r.size()) - params));
  }

  static constexpr double kPixelSigmaFloor = 0.01;  // px: below any corner detector's

  const CalibDataset& d_;
  const RigCalibration& init_;
  const LsqOptions& opt_;
  const std::vector<Vec3> corners_;  ///< the board's corners in T, once
  std::map<std::string, std::array<double, 6>> hand_;
  std::array<double, 6> target_;
  std::vector<std::array<double, 6>> corr_;
  const bool given_robot_, priors_;
  double pixel_sigma_, sigma_rad_, sigma_m_;  ///< the noises the priors weigh (RobotPrior reads them at every evaluation)
  ceres::Problem problem_;
  std::vector<ceres::ResidualBlockId> corner_blocks_, prior_blocks_;
  int iterations_ = 0;
  ceres::Solver::Options so_;
  ceres::Solver::Summary summary_;
};

double rms_over_cameras(const CalibDataset& d, const RigCalibration& c) {
  double sum = 0;
  for (const auto& [name, X] : c.X_hand) sum += std::pow(reprojection_rms(d, c, name), 2);
  return std::sqrt(sum / std::max<std::size_t>(1, c.X_hand.size()));
}

}  // namespace

LsqResult refine_lsq(const CalibDataset& d, const RigCalibration& init, const LsqOptions& opt) {
  LsqResult out;
  out.calib = init;
  out.calib.method = init.method + "+lsq";
  LsqBundle bundle(d, init, opt);
  if (bundle.residuals() == 0) {
    out.status = CalibStatus::InsufficientData;
    out.message = "no corner observations";
    return out;
  }
  out.initial_rms_px = rms_over_cameras(d, init);
  bundle.solve(out);
  if (out.ok()) out.final_rms_px = rms_over_cameras(d, out.calib);
  return out;
}

}  // namespace vgrip
