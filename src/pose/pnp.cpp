#include "vgrip/pose/pnp.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <random>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/pose/multiview.hpp"
#include "vgrip/pose/point_checks.hpp"

namespace vgrip {

const char* to_string(PnpSeed s) {
  switch (s) {
    case PnpSeed::SqPnP: return "sqpnp";
    case PnpSeed::Ippe: return "ippe";
    case PnpSeed::EPnP: return "epnp";
  }
  return "?";
}

namespace {

Transform from_rvec_tvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  const Vec3 w(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  Transform X = Transform::Identity();
  X.linear() = rotation_exp(w);
  X.translation() = Vec3(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return X;
}

// OpenCV solves on normalised ideal coordinates (identity K, no distortion): vgrip's camera model,
// skew included, stays the one reference for pixels. Returns every solution OpenCV offers.
std::vector<Transform> cv_solve_all(const std::vector<Vec3>& p_W, const std::vector<Vec2>& xn,
                                    const std::vector<int>& idx, int flag, std::string* error = nullptr) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (int i : idx) {
    obj.emplace_back(p_W[i].x(), p_W[i].y(), p_W[i].z());
    img.emplace_back(xn[i].x(), xn[i].y());
  }
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::solvePnPGeneric(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvecs, tvecs, false,
                        static_cast<cv::SolvePnPMethod>(flag));
  } catch (const cv::Exception& e) {
    if (error) *error = e.what();  // OpenCV rejects some degenerate inputs by throwing: no seed, and why
    return {};
  }
  std::vector<Transform> out;
  for (std::size_t k = 0; k < rvecs.size(); ++k) {
    cv::Mat r, t;
    rvecs[k].convertTo(r, CV_64F);
    tvecs[k].convertTo(t, CV_64F);
    const Transform X = from_rvec_tvec(r, t);
    if (X.matrix().allFinite()) out.push_back(X);
  }
  return out;
}

double sq_reproj(const PinholeCamera& cam, const Transform& X_CW, const Vec3& p_W, const Vec2& px) {
  const auto u = cam.project(X_CW * p_W);
  return u ? (*u - px).squaredNorm() : INFINITY;
}

bool planar(const std::vector<Vec3>& p) {
  const Vec3 c = centroid(p);
  Mat3 C = Mat3::Zero();
  for (const Vec3& q : p) C += (q - c) * (q - c).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> es(C, Eigen::EigenvaluesOnly);
  return es.eigenvalues()[0] <= 1e-12 * std::max(1e-300, es.eigenvalues()[2]);
}

}  // namespace

PnpResult refine_pnp(const PinholeCamera& cam, const std::vector<Vec3>& p_W, const std::vector<Vec2>& px,
                     const Transform& X_CW0, double pixel_sigma, int max_iterations) {
  PnpResult res = refine_multiview({PoseView{&cam, Transform::Identity(), p_W, px}}, X_CW0, pixel_sigma, max_iterations);
  res.inliers.resize(p_W.size());
  std::iota(res.inliers.begin(), res.inliers.end(), 0);
  return res;
}

namespace {

/// The inputs PnP needs, checked; the pixels undistorted into xn. Empty: fine, else why not (fit's status set).
bool check_pnp_inputs(const PinholeCamera& cam, const std::vector<Vec3>& p_W, const std::vector<Vec2>& px,
                      const PnpOptions& opt, std::vector<Vec2>& xn, PoseFit& fit) {
  if (p_W.size() != px.size()) {
    fit.message = "model points and pixels differ in number";
    return false;
  }
  const std::size_t min_n = opt.seed == PnpSeed::SqPnP ? 3 : 4;
  if (p_W.size() < std::max<std::size_t>(min_n, opt.ransac ? 5 : min_n)) {
    fit.status = FitStatus::TooFewPoints;
    fit.message = "PnP needs at least " + std::to_string(opt.ransac ? 5 : min_n) + " points, got " +
                  std::to_string(p_W.size());
    return false;
  }
  if (!all_finite(p_W)) {
    fit.message = "a model point is not finite";
    return false;
  }
  for (const Vec2& u : px)
    if (!u.allFinite()) {
      fit.message = "a pixel is not finite";
      return false;
    }
  if (second_spread(p_W) < 1e-9) {
    fit.status = FitStatus::Degenerate;
    fit.message = "model points are collinear or coincident";
    return false;
  }
  if (opt.seed == PnpSeed::Ippe && !planar(p_W)) {
    fit.status = FitStatus::InvalidInput;
    fit.message = "IPPE needs coplanar model points";
    return false;
  }
  xn.resize(px.size());
  for (std::size_t i = 0; i < px.size(); ++i) {
    const auto x = cam.undistort(px[i]);
    if (!x) {
      fit.message = "pixel " + std::to_string(i) + " cannot be undistorted";
      return false;
    }
    xn[i] = *x;
  }
  return true;
}

/// RANSAC over minimal AP3P samples: the largest set of points within the threshold of one hypothesis.
std::vector<int> ransac_inliers(const PinholeCamera& cam, const std::vector<Vec3>& p_W, const std::vector<Vec2>& px,
                                const std::vector<Vec2>& xn, const std::vector<int>& idx, const PnpOptions& opt) {
  std::mt19937 rng(opt.ransac_seed);
  const double th2 = opt.ransac_threshold_px * opt.ransac_threshold_px;
  std::vector<int> best;
  for (int it = 0; it < opt.ransac_iterations; ++it) {
    std::vector<int> sample = idx;
    for (int k = 0; k < 4; ++k) std::swap(sample[k], sample[k + rng() % (sample.size() - k)]);
    sample.resize(4);
    for (const Transform& Xh : cv_solve_all(p_W, xn, sample, cv::SOLVEPNP_AP3P)) {
      std::vector<int> in;
      for (int i : idx)
        if (sq_reproj(cam, Xh, p_W[i], px[i]) < th2) in.push_back(i);
      if (in.size() > best.size()) best = in;
    }
  }
  return best;
}

}  // namespace

PnpResult solve_pnp(const PinholeCamera& cam, const std::vector<Vec3>& p_W, const std::vector<Vec2>& px,
                    const PnpOptions& opt) {
  PnpResult res;
  res.covariance.setZero();
  PoseFit& fit = res.fit;
  std::vector<Vec2> xn;
  if (!check_pnp_inputs(cam, p_W, px, opt, xn, fit)) return res;
  const std::size_t min_n = opt.seed == PnpSeed::SqPnP ? 3 : 4;
  const int flag = opt.seed == PnpSeed::SqPnP ? cv::SOLVEPNP_SQPNP
                   : opt.seed == PnpSeed::Ippe ? cv::SOLVEPNP_IPPE
                                               : cv::SOLVEPNP_EPNP;
  std::vector<int> idx(p_W.size());
  std::iota(idx.begin(), idx.end(), 0);
  if (opt.ransac) {
    const std::vector<int> best = ransac_inliers(cam, p_W, px, xn, idx, opt);
    if (best.size() < min_n + 1) {
      fit.status = FitStatus::NoConvergence;
      fit.message = "RANSAC found no consensus of at least " + std::to_string(min_n + 1) + " points";
      return res;
    }
    idx = best;
  }

  // Few points admit several minima: every seed OpenCV offers (and EPnP's) is refined, the lowest
  // reprojection cost kept.
  std::string cv_error;
  std::vector<Transform> seeds = cv_solve_all(p_W, xn, idx, flag, &cv_error);
  if (flag != cv::SOLVEPNP_EPNP && idx.size() >= 4)
    for (const Transform& X : cv_solve_all(p_W, xn, idx, cv::SOLVEPNP_EPNP, cv_error.empty() ? &cv_error : nullptr)) seeds.push_back(X);
  if (seeds.empty()) {
    fit.status = FitStatus::NoConvergence;
    fit.message = std::string("OpenCV ") + to_string(opt.seed) + " found no pose" + (cv_error.empty() ? "" : ": " + cv_error);
    return res;
  }
  std::vector<Vec3> pw;
  std::vector<Vec2> uv;
  for (int i : idx) {
    pw.push_back(p_W[i]);
    uv.push_back(px[i]);
  }
  bool have = false;
  for (const Transform& X : seeds) {
    PnpResult cand;
    if (opt.refine) {
      cand = refine_pnp(cam, pw, uv, X, opt.pixel_sigma);
    } else {
      cand.covariance.setZero();
      cand.fit.X = X;
      double c = 0;
      for (std::size_t i = 0; i < pw.size(); ++i) c += sq_reproj(cam, X, pw[i], uv[i]);
      cand.fit.rms = std::sqrt(c / static_cast<double>(pw.size()));
      cand.fit.status = std::isfinite(c) ? FitStatus::Ok : FitStatus::NoConvergence;
    }
    if (cand.fit.ok() && (!have || cand.fit.rms < res.fit.rms)) {
      res = cand;
      have = true;
    }
  }
  if (!have) {
    res.fit.status = FitStatus::NoConvergence;
    res.fit.message = "no seed converged to a pose in front of the camera";
    return res;
  }
  res.inliers = idx;
  return res;
}

}  // namespace vgrip
