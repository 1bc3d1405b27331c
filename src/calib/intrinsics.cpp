#include "vgrip/calib/intrinsics.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <filesystem>
#include <glob.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "ceres_pose.hpp"
#include "vgrip/camera/projection.hpp"
#include "vgrip/pose/pnp.hpp"

namespace vgrip {

namespace {

using calib_detail::from_params;
using calib_detail::to_params;

// One corner of one view: the board point through the view's pose X_CT and the camera's unknowns.
struct IntrinsicCornerCost {
  Vec3 p_T;
  Vec2 uv;
  template <typename T>
  bool operator()(const T* k, const T* d, const T* pose, T* res) const {
    const T pt[3] = {T(p_T.x()), T(p_T.y()), T(p_T.z())};
    T p_C[3];
    ceres::AngleAxisRotatePoint(pose, pt, p_C);
    for (int i = 0; i < 3; ++i) p_C[i] += pose[3 + i];
    if (!(p_C[2] > T(1e-6))) return false;
    T u[2];
    project_plumb_bob(k, d, p_C, u);
    res[0] = u[0] - T(uv.x());
    res[1] = u[1] - T(uv.y());
    return true;
  }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

IntrinsicsResult calibrate_intrinsics(const ChessboardTarget& board, int width, int height,
                                      const std::vector<std::vector<Vec2>>& views, const IntrinsicsOptions& opt) {
  IntrinsicsResult out;
  const std::vector<Vec3> corners = board.corners();
  if (views.size() < 3) {
    out.status = CalibStatus::InsufficientData;
    out.message = "camera calibration needs 3 views of the board or more, got " + std::to_string(views.size());
    return out;
  }
  if (width <= 0 || height <= 0) {
    out.status = CalibStatus::InvalidOptions;
    out.message = "image size must be positive";
    return out;
  }
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (views[i].size() != corners.size()) {
      out.status = CalibStatus::InvalidInput;
      out.message = "view " + std::to_string(i + 1) + ": " + std::to_string(views[i].size()) + " corners, the board has " +
                    std::to_string(corners.size());
      return out;
    }
    for (const Vec2& p : views[i])
      if (!p.allFinite()) {
        out.status = CalibStatus::InvalidInput;
        out.message = "view " + std::to_string(i + 1) + ": a corner that is not finite";
        return out;
      }
  }
  // Start: Zhang's homography constraints with the principal point at the centre (OpenCV's
  // initCameraMatrix2D), no distortion; each view's pose by planar PnP through it.
  std::vector<std::vector<cv::Point3f>> obj(views.size());
  std::vector<std::vector<cv::Point2f>> img(views.size());
  for (std::size_t i = 0; i < views.size(); ++i)
    for (std::size_t j = 0; j < corners.size(); ++j) {
      obj[i].emplace_back(static_cast<float>(corners[j].x()), static_cast<float>(corners[j].y()), 0.f);
      img[i].emplace_back(static_cast<float>(views[i][j].x()), static_cast<float>(views[i][j].y()));
    }
  const cv::Mat K0 = cv::initCameraMatrix2D(obj, img, cv::Size(width, height), 0);
  double k[5] = {K0.at<double>(0, 0), K0.at<double>(1, 1), 0, K0.at<double>(0, 2), K0.at<double>(1, 2)};
  double dist[5] = {0, 0, 0, 0, 0};
  if (!(std::isfinite(k[0]) && std::isfinite(k[1]) && k[0] > 0 && k[1] > 0)) {
    out.status = CalibStatus::Degenerate;
    out.message = "no focal length fits the views (are they all of one plane seen head-on?)";
    return out;
  }
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.intr.fx = k[0], cam.intr.fy = k[1], cam.intr.cx = k[3], cam.intr.cy = k[4];
  std::vector<std::array<double, 6>> poses(views.size());
  PnpOptions po;
  po.seed = PnpSeed::Ippe;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const PnpResult r = solve_pnp(cam, corners, views[i], po);
    if (!r.fit.ok()) {
      out.status = CalibStatus::Degenerate;
      out.message = "view " + std::to_string(i + 1) + ": no board pose (" + r.fit.message + ")";
      return out;
    }
    to_params(r.fit.X, poses[i].data());
  }

  // One loss for every corner, so that its threshold can follow the noise (LossFunctionWrapper::Reset).
  ceres::Problem::Options po_problem;
  po_problem.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po_problem);
  const bool robust = opt.huber_px > 0;
  ceres::LossFunctionWrapper loss(robust ? new ceres::HuberLoss(opt.huber_px) : nullptr, ceres::TAKE_OWNERSHIP);
  std::vector<ceres::ResidualBlockId> blocks;
  for (std::size_t i = 0; i < views.size(); ++i)
    for (std::size_t j = 0; j < corners.size(); ++j)
      blocks.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<IntrinsicCornerCost, 2, 5, 5, 6>(new IntrinsicCornerCost{corners[j], views[i][j]}),
          robust ? &loss : nullptr, k, dist, poses[i].data()));
  std::vector<int> fixed_k, fixed_d;
  if (!opt.skew) fixed_k.push_back(2);
  if (opt.fix_k3) fixed_d.push_back(4);
  if (!fixed_k.empty()) problem.SetManifold(k, new ceres::SubsetManifold(5, fixed_k));
  if (!fixed_d.empty()) problem.SetManifold(dist, new ceres::SubsetManifold(5, fixed_d));
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = 1e-14;
  so.parameter_tolerance = 1e-14;
  so.gradient_tolerance = 1e-14;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.iterations = static_cast<int>(summary.iterations.size());
  if (robust && opt.huber_sigmas > 0 && summary.IsSolutionUsable()) {
    // Down-weigh only what the noise cannot explain: the threshold at huber_sigmas times the corners'
    // noise (from the median residual), not below huber_px. A fixed 1 px cut 13 % of the residuals
    // of 0.5 px noise and cost 7 % in focal length error against plain least squares.
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = blocks;
    eo.apply_loss_function = false;
    std::vector<double> r0;
    problem.Evaluate(eo, nullptr, &r0, nullptr, nullptr);
    for (double& v : r0) v = std::abs(v);
    const double sigma = 1.4826 * median(r0);
    loss.Reset(new ceres::HuberLoss(std::max(opt.huber_px, opt.huber_sigmas * sigma * std::sqrt(2.0))), ceres::TAKE_OWNERSHIP);
    ceres::Solve(so, &problem, &summary);
    out.iterations += static_cast<int>(summary.iterations.size());
  }
  if (!summary.IsSolutionUsable()) {
    out.status = CalibStatus::SolverFailed;
    out.message = "Ceres: " + summary.message;
    return out;
  }
  cam.intr = {k[0], k[1], k[2], k[3], k[4]};
  cam.dist = {dist[0], dist[1], dist[2], dist[3], dist[4]};
  out.camera = cam;

  // Residuals without the loss (what a person reads as px), per view and overall.
  ceres::Problem::EvaluateOptions raw;
  raw.residual_blocks = blocks;
  raw.apply_loss_function = false;
  std::vector<double> r;
  problem.Evaluate(raw, nullptr, &r, nullptr, nullptr);
  const std::size_t per_view = 2 * corners.size();
  double ss = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    double s = 0;
    for (std::size_t j = 0; j < per_view; ++j) s += r[i * per_view + j] * r[i * per_view + j];
    out.view_rms_px.push_back(std::sqrt(s / static_cast<double>(corners.size())));
    ss += s;
    out.X_CT.push_back(from_params(poses[i].data()));
  }
  out.rms_px = std::sqrt(ss / static_cast<double>(views.size() * corners.size()));
  const double med = median(out.view_rms_px);
  for (std::size_t i = 0; i < views.size(); ++i)
    if (out.view_rms_px[i] > opt.outlier_factor * med) out.outliers.push_back(i);
  std::sort(out.outliers.begin(), out.outliers.end(),
            [&](std::size_t a, std::size_t b) { return out.view_rms_px[a] > out.view_rms_px[b]; });

  // Standard deviations: sigma^2 (J^T J)^-1 in the tangent space (the fixed entries have no column),
  // sigma^2 the per-axis residual variance over the redundancy.
  ceres::Problem::EvaluateOptions eo;
  eo.residual_blocks = blocks;
  eo.parameter_blocks = {k, dist};
  for (auto& p : poses) eo.parameter_blocks.push_back(p.data());
  std::vector<double> rw;
  ceres::CRSMatrix crs;
  problem.Evaluate(eo, nullptr, &rw, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int i = 0; i < crs.num_rows; ++i)
    for (int c = crs.rows[i]; c < crs.rows[i + 1]; ++c) J(i, crs.cols[c]) = crs.values[c];
  double ssw = 0;
  for (double v : rw) ssw += v * v;
  const double dof = std::max(1.0, static_cast<double>(crs.num_rows - crs.num_cols));
  const Eigen::MatrixXd N = J.transpose() * J;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(N);
  if (lu.isInvertible()) {
    const Eigen::MatrixXd cov = lu.inverse() * (ssw / dof);
    int col = 0;
    for (int p = 0; p < 10; ++p) {
      const bool fixed = (p == 2 && !opt.skew) || (p == 9 && opt.fix_k3);
      if (fixed) continue;
      out.stddev[p] = std::sqrt(std::max(0.0, cov(col, col)));
      ++col;
    }
  }
  out.status = CalibStatus::Ok;
  return out;
}

std::vector<std::string> image_files(const std::string& pattern) {
  std::vector<std::string> files;
  namespace fs = std::filesystem;
  if (fs::is_directory(pattern)) {
    for (const auto& e : fs::directory_iterator(pattern))
      if (e.is_regular_file()) files.push_back(e.path().string());
  } else {
    glob_t g{};
    if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
      for (std::size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
    globfree(&g);
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::runtime_error(pattern + ": no image file matches");
  return files;
}

BoardViews detect_board_views(const std::vector<std::string>& files, const ChessboardTarget& board,
                              const std::function<void(std::size_t, std::size_t)>& progress) {
  BoardViews out;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const cv::Mat img = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw std::runtime_error(files[i] + ": cannot be read as an image");
    if (i == 0) out.width = img.cols, out.height = img.rows;
    if (img.cols != out.width || img.rows != out.height)
      throw std::runtime_error(files[i] + ": " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + ", but " + files[0] +
                               " is " + std::to_string(out.width) + "x" + std::to_string(out.height) + ": one camera's images are one size");
    GrayImage g;
    g.width = img.cols;
    g.height = img.rows;
    g.pixels.assign(img.datastart, img.dataend);
    if (auto px = detect_chessboard(g, board)) {
      out.files.push_back(files[i]);
      out.views.push_back(std::move(*px));
    } else {
      out.not_found.push_back(files[i]);
    }
    if (progress) progress(i + 1, files.size());
  }
  if (out.views.empty())
    throw std::runtime_error("a " + std::to_string(board.cols) + "x" + std::to_string(board.rows) + " chessboard (inner corners) is in none of the " +
                             std::to_string(files.size()) + " images (first: " + files[0] + "); check --cols and --rows");
  return out;
}

}  // namespace vgrip
