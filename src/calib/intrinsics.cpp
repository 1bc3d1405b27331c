#include "vgrip/calib/intrinsics.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <utility>

#include "ceres_pose.hpp"
#include "vgrip/camera/projection.hpp"
#include "vgrip/pose/pnp.hpp"

namespace vgrip {

namespace {

using calib_detail::from_params;
using calib_detail::to_params;

// One corner of one view: the board point through the shot's board pose X_C1T and the camera's unknowns;
// camera 2 through the pair's X_C1C2 as well (p_C2 = X_C1C2^-1 X_C1T p_T).
struct IntrinsicCornerCost {
  Vec3 p_T;
  Vec2 uv;
  template <typename T>
  bool operator()(const T* k, const T* d, const T* pose, T* res) const {
    const T pt[3] = {T(p_T.x()), T(p_T.y()), T(p_T.z())};
    T p_C[3];
    ceres::AngleAxisRotatePoint(pose, pt, p_C);
    for (int i = 0; i < 3; ++i) p_C[i] += pose[3 + i];
    return calib_detail::reprojection_residual(k, d, p_C, uv, res);
  }
  template <typename T>
  bool operator()(const T* k, const T* d, const T* pose, const T* rig, T* res) const {
    const T pt[3] = {T(p_T.x()), T(p_T.y()), T(p_T.z())};
    T p_C1[3], p_C2[3];
    ceres::AngleAxisRotatePoint(pose, pt, p_C1);
    for (int i = 0; i < 3; ++i) p_C1[i] += pose[3 + i];
    calib_detail::inverse_transform_point(rig, p_C1, p_C2);
    return calib_detail::reprojection_residual(k, d, p_C2, uv, res);
  }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

std::string check_views(const std::vector<Vec3>& corners, const std::vector<std::vector<Vec2>>& views, CalibStatus& status) {
  for (std::size_t i = 0; i < views.size(); ++i) {
    status = CalibStatus::InvalidInput;
    if (views[i].size() != corners.size())
      return "view " + std::to_string(i + 1) + ": " + std::to_string(views[i].size()) + " corners, the board has " +
             std::to_string(corners.size());
  }
  return "";
}

// Each view: as many ids as points, kMinViewPoints or more, every id on the board and once, every point finite.
std::string check_views(const std::vector<Vec3>& corners, const std::vector<BoardView>& views, CalibStatus& status) {
  for (std::size_t i = 0; i < views.size(); ++i) {
    status = CalibStatus::InvalidInput;
    const BoardView& v = views[i];
    const std::string name = "view " + std::to_string(i + 1) + ": ";
    if (v.ids.size() != v.px.size())
      return name + std::to_string(v.px.size()) + " points but " + std::to_string(v.ids.size()) + " ids";
    if (v.px.size() < kMinViewPoints)
      return name + std::to_string(v.px.size()) + " points of the board, a view needs " + std::to_string(kMinViewPoints) + " or more";
    std::vector<bool> seen(corners.size(), false);
    for (int id : v.ids) {
      if (id < 0 || static_cast<std::size_t>(id) >= corners.size())
        return name + "point id " + std::to_string(id) + " is not on the board (" + std::to_string(corners.size()) + " points)";
      if (seen[id]) return name + "point id " + std::to_string(id) + " twice";
      seen[id] = true;
    }
    for (const Vec2& p : v.px)
      if (!p.allFinite()) return name + "a corner that is not finite";
  }
  return "";
}

std::vector<BoardView> whole_views(const std::vector<std::vector<Vec2>>& views) {
  std::vector<BoardView> out;
  out.reserve(views.size());
  for (const auto& v : views) out.push_back(whole_view(v));
  return out;
}

std::vector<std::optional<BoardView>> whole_views(const std::vector<std::optional<std::vector<Vec2>>>& views) {
  std::vector<std::optional<BoardView>> out;
  out.reserve(views.size());
  for (const auto& v : views) out.push_back(v ? std::optional<BoardView>(whole_view(*v)) : std::nullopt);
  return out;
}

// The board points a view shows, in the view's order.
std::vector<Vec3> points_of(const std::vector<Vec3>& corners, const BoardView& v) {
  std::vector<Vec3> p;
  p.reserve(v.ids.size());
  for (int id : v.ids) p.push_back(corners[id]);
  return p;
}

// One camera of the bundle: its parameters and, per shot, its view (nullptr: not seen).
struct BundleCamera {
  double k[5], d[5];
  std::vector<const BoardView*> views;
  std::vector<double> view_rms;
  std::array<double, 10> stddev{};
};

// The bundle over every corner of every view of one or two cameras: intrinsics, distortion, each shot's
// board pose in camera 1 and, with two cameras, X_C1C2; Huber loss, first at huber_px, then at
// huber_sigmas times the corners' noise.
class CameraBundle {
 public:
  CameraBundle(const std::vector<Vec3>& corners, std::vector<BundleCamera>& cams, std::vector<std::array<double, 6>>& poses,
               double* rig, const IntrinsicsOptions& opt)
      : corners_(corners), cams_(cams), poses_(poses), rig_(rig), opt_(opt), problem_(problem_options()),
        loss_(opt.huber_px > 0 ? new ceres::HuberLoss(opt.huber_px) : nullptr, ceres::TAKE_OWNERSHIP) {
    ceres::LossFunction* loss = opt.huber_px > 0 ? &loss_ : nullptr;
    for (std::size_t c = 0; c < cams_.size(); ++c)
      for (std::size_t i = 0; i < poses_.size(); ++i) {
        const BoardView* v = cams_[c].views[i];
        if (!v) continue;
        for (std::size_t j = 0; j < v->ids.size(); ++j) {
          auto* cost = new IntrinsicCornerCost{corners[v->ids[j]], v->px[j]};
          blocks_.push_back(c == 0 ? problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<IntrinsicCornerCost, 2, 5, 5, 6>(cost), loss,
                                                               cams_[c].k, cams_[c].d, poses_[i].data())
                                   : problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<IntrinsicCornerCost, 2, 5, 5, 6, 6>(cost),
                                                               loss, cams_[c].k, cams_[c].d, poses_[i].data(), rig_));
          owner_.push_back({c, i});
        }
      }
    std::vector<int> fixed_k, fixed_d;
    if (!opt.skew) fixed_k.push_back(2);
    if (opt.no_distortion)
      fixed_d = {0, 1, 2, 3, 4};
    else if (opt.fix_k3)
      fixed_d.push_back(4);
    for (auto& cam : cams_) {
      if (!fixed_k.empty()) problem_.SetManifold(cam.k, new ceres::SubsetManifold(5, fixed_k));
      if (fixed_d.size() == 5)
        problem_.SetParameterBlockConstant(cam.d);
      else if (!fixed_d.empty())
        problem_.SetManifold(cam.d, new ceres::SubsetManifold(5, fixed_d));
    }
    so_.linear_solver_type = ceres::DENSE_SCHUR;
    so_.max_num_iterations = opt.max_iterations;
    so_.function_tolerance = so_.parameter_tolerance = so_.gradient_tolerance = 1e-14;
    so_.logging_type = ceres::SILENT;
  }

  /// Solves; false with the reason where Ceres gives nothing usable.
  bool solve(int& iterations, std::string& why) {
    ceres::Solver::Summary summary;
    ceres::Solve(so_, &problem_, &summary);
    iterations = static_cast<int>(summary.iterations.size());
    if (summary.IsSolutionUsable() && opt_.huber_px > 0 && opt_.huber_sigmas > 0) {
      // Down-weigh only what the noise cannot explain: a fixed 1 px cut 13 % of the residuals of
      // 0.5 px noise and cost 7 % in focal length error against plain least squares.
      std::vector<double> r = residuals();
      for (double& v : r) v = std::abs(v);
      const double sigma = 1.4826 * median(r);  // per axis; the 2D threshold is sqrt(2) times
      loss_.Reset(new ceres::HuberLoss(std::max(opt_.huber_px, opt_.huber_sigmas * sigma * std::sqrt(2.0))), ceres::TAKE_OWNERSHIP);
      ceres::Solve(so_, &problem_, &summary);
      iterations += static_cast<int>(summary.iterations.size());
    }
    if (!summary.IsSolutionUsable()) why = "Ceres: " + summary.message;
    return summary.IsSolutionUsable();
  }

  /// Per-view RMS into each camera; the RMS over every corner.
  double view_errors() {
    const std::vector<double> r = residuals();
    std::vector<std::vector<double>> ss(cams_.size(), std::vector<double>(poses_.size(), 0.0));
    double total = 0;
    for (std::size_t b = 0; b < owner_.size(); ++b) {
      const double e = r[2 * b] * r[2 * b] + r[2 * b + 1] * r[2 * b + 1];
      ss[owner_[b].first][owner_[b].second] += e;
      total += e;
    }
    for (std::size_t c = 0; c < cams_.size(); ++c) {
      cams_[c].view_rms.clear();
      for (std::size_t i = 0; i < poses_.size(); ++i)
        if (const BoardView* v = cams_[c].views[i]) cams_[c].view_rms.push_back(std::sqrt(ss[c][i] / static_cast<double>(v->ids.size())));
    }
    return std::sqrt(total / static_cast<double>(std::max<std::size_t>(1, owner_.size())));
  }

  /// Standard deviations of every camera's parameters (0 where fixed) and, with a rig, of X_C1C2's
  /// six (rotation vector rad, translation m): sigma^2 (J^T J)^-1 in the tangent space, sigma from the
  /// residuals. False where J^T J is singular.
  bool standard_deviations(std::array<double, 6>* rig_stddev) {
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = blocks_;
    for (auto& cam : cams_) {
      eo.parameter_blocks.push_back(cam.k);
      if (!opt_.no_distortion) eo.parameter_blocks.push_back(cam.d);  // a constant block has no columns to invert
    }
    if (rig_) eo.parameter_blocks.push_back(rig_);
    for (auto& p : poses_)
      if (problem_.HasParameterBlock(p.data())) eo.parameter_blocks.push_back(p.data());
    std::vector<double> r;
    ceres::CRSMatrix crs;
    if (!problem_.Evaluate(eo, nullptr, &r, nullptr, &crs)) return false;
    const Eigen::MatrixXd J = calib_detail::dense(crs);
    double ss = 0;
    for (double v : r) ss += v * v;
    const double dof = std::max(1.0, static_cast<double>(crs.num_rows - crs.num_cols));
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(J.transpose() * J);
    if (!lu.isInvertible()) return false;
    const Eigen::VectorXd var = lu.inverse().diagonal() * (ss / dof);
    int col = 0;
    for (auto& cam : cams_)
      for (int p = 0; p < 10; ++p) {
        if ((p == 2 && !opt_.skew) || (p >= 5 && opt_.no_distortion) || (p == 9 && opt_.fix_k3)) continue;
        cam.stddev[p] = std::sqrt(std::max(0.0, var[col++]));
      }
    if (rig_ && rig_stddev)
      for (int p = 0; p < 6; ++p) (*rig_stddev)[p] = std::sqrt(std::max(0.0, var[col++]));
    return true;
  }

 private:
  static ceres::Problem::Options problem_options() {
    ceres::Problem::Options o;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one loss for every corner, reset between solves
    return o;
  }
  std::vector<double> residuals() {
    ceres::Problem::EvaluateOptions eo;
    eo.residual_blocks = blocks_;
    eo.apply_loss_function = false;
    std::vector<double> r;
    problem_.Evaluate(eo, nullptr, &r, nullptr, nullptr);
    return r;
  }

  const std::vector<Vec3>& corners_;
  std::vector<BundleCamera>& cams_;
  std::vector<std::array<double, 6>>& poses_;
  double* rig_;
  const IntrinsicsOptions& opt_;
  ceres::Problem problem_;
  ceres::LossFunctionWrapper loss_;
  std::vector<ceres::ResidualBlockId> blocks_;
  std::vector<std::pair<std::size_t, std::size_t>> owner_;  ///< per residual block: camera, shot
  ceres::Solver::Options so_;
};

PinholeCamera camera_of(const BundleCamera& b, int width, int height) {
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.intr = {b.k[0], b.k[1], b.k[2], b.k[3], b.k[4]};
  c.dist = {b.d[0], b.d[1], b.d[2], b.d[3], b.d[4]};
  return c;
}

std::vector<std::size_t> outliers_of(const std::vector<double>& rms, double factor) {
  const double med = median(rms);
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < rms.size(); ++i)
    if (rms[i] > factor * med) out.push_back(i);
  std::sort(out.begin(), out.end(), [&](std::size_t a, std::size_t b) { return rms[a] > rms[b]; });
  return out;
}

}  // namespace

IntrinsicsResult calibrate_intrinsics(const ChessboardTarget& board, int width, int height,
                                      const std::vector<std::vector<Vec2>>& views, const IntrinsicsOptions& opt) {
  return calibrate_intrinsics(board.corners(), width, height, views, opt);
}

IntrinsicsResult calibrate_intrinsics(const std::vector<Vec3>& corners, int width, int height,
                                      const std::vector<std::vector<Vec2>>& views, const IntrinsicsOptions& opt) {
  IntrinsicsResult out;
  if (std::string why = check_views(corners, views, out.status); !why.empty()) {
    out.message = why;
    return out;
  }
  return calibrate_intrinsics(corners, width, height, whole_views(views), opt);
}

IntrinsicsResult calibrate_intrinsics(const std::vector<Vec3>& corners, int width, int height, const std::vector<BoardView>& views,
                                      const IntrinsicsOptions& opt) {
  IntrinsicsResult out;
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
  if (std::string why = check_views(corners, views, out.status); !why.empty()) {
    out.message = why;
    return out;
  }
  // Start: Zhang's homography constraints with the principal point at the centre (OpenCV's
  // initCameraMatrix2D), no distortion; each view's pose by planar PnP through it.
  std::vector<std::vector<cv::Point3f>> obj(views.size());
  std::vector<std::vector<cv::Point2f>> img(views.size());
  for (std::size_t i = 0; i < views.size(); ++i)
    for (std::size_t j = 0; j < views[i].ids.size(); ++j) {
      const Vec3& p = corners[views[i].ids[j]];
      obj[i].emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
      img[i].emplace_back(static_cast<float>(views[i].px[j].x()), static_cast<float>(views[i].px[j].y()));
    }
  const cv::Mat K0 = cv::initCameraMatrix2D(obj, img, cv::Size(width, height), 0);
  std::vector<BundleCamera> cams(1);
  BundleCamera& b = cams[0];
  const double k0[5] = {K0.at<double>(0, 0), K0.at<double>(1, 1), 0, K0.at<double>(0, 2), K0.at<double>(1, 2)};
  std::copy(k0, k0 + 5, b.k);
  std::fill(b.d, b.d + 5, 0.0);
  if (!(std::isfinite(b.k[0]) && std::isfinite(b.k[1]) && b.k[0] > 0 && b.k[1] > 0)) {
    out.status = CalibStatus::Degenerate;
    out.message = "no focal length fits the views (are they all of one plane seen head-on?)";
    return out;
  }
  const PinholeCamera start = camera_of(b, width, height);
  std::vector<std::array<double, 6>> poses(views.size());
  PnpOptions po;
  po.seed = PnpSeed::Ippe;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const PnpResult r = solve_pnp(start, points_of(corners, views[i]), views[i].px, po);
    if (!r.fit.ok()) {
      out.status = CalibStatus::Degenerate;
      out.message = "view " + std::to_string(i + 1) + ": no board pose (" + r.fit.message + ")";
      return out;
    }
    to_params(r.fit.X, poses[i].data());
    b.views.push_back(&views[i]);
  }
  CameraBundle bundle(corners, cams, poses, nullptr, opt);
  if (!bundle.solve(out.iterations, out.message)) {
    out.status = CalibStatus::SolverFailed;
    return out;
  }
  out.rms_px = bundle.view_errors();
  bundle.standard_deviations(nullptr);
  out.camera = camera_of(b, width, height);
  out.view_rms_px = b.view_rms;
  out.stddev = b.stddev;
  for (const auto& p : poses) out.X_CT.push_back(from_params(p.data()));
  out.outliers = outliers_of(out.view_rms_px, opt.outlier_factor);
  out.status = CalibStatus::Ok;
  return out;
}

StereoResult calibrate_stereo(const std::vector<Vec3>& board, int w1, int h1, int w2, int h2,
                              const std::vector<std::optional<std::vector<Vec2>>>& views1,
                              const std::vector<std::optional<std::vector<Vec2>>>& views2, const IntrinsicsOptions& opt) {
  return calibrate_stereo(board, w1, h1, w2, h2, whole_views(views1), whole_views(views2), opt);
}

StereoResult calibrate_stereo(const std::vector<Vec3>& board, int w1, int h1, int w2, int h2,
                              const std::vector<std::optional<BoardView>>& views1, const std::vector<std::optional<BoardView>>& views2,
                              const IntrinsicsOptions& opt) {
  StereoResult out;
  if (views1.size() != views2.size()) {
    out.status = CalibStatus::InvalidInput;
    out.message = "camera 1 has " + std::to_string(views1.size()) + " shots, camera 2 " + std::to_string(views2.size()) +
                  ": stereo calibration needs synchronised pairs";
    return out;
  }
  // Each camera on its own views first: the start of the pair's bundle.
  std::vector<BoardView> own[2];
  std::vector<std::size_t> shot_of[2];
  for (std::size_t i = 0; i < views1.size(); ++i) {
    if (views1[i]) own[0].push_back(*views1[i]), shot_of[0].push_back(i);
    if (views2[i]) own[1].push_back(*views2[i]), shot_of[1].push_back(i);
  }
  out.cam1 = calibrate_intrinsics(board, w1, h1, own[0], opt);
  out.cam2 = calibrate_intrinsics(board, w2, h2, own[1], opt);
  for (const auto* r : {&out.cam1, &out.cam2})
    if (!r->ok()) {
      out.status = r->status;
      out.message = std::string(r == &out.cam1 ? "camera 1: " : "camera 2: ") + r->message;
      return out;
    }
  // X_C1C2 from the shots both saw (chordal mean of X_C1T X_C2T^-1).
  std::vector<std::optional<Transform>> X1(views1.size()), X2(views1.size());
  for (std::size_t v = 0; v < shot_of[0].size(); ++v) X1[shot_of[0][v]] = out.cam1.X_CT[v];
  for (std::size_t v = 0; v < shot_of[1].size(); ++v) X2[shot_of[1][v]] = out.cam2.X_CT[v];
  Mat3 Rs = Mat3::Zero();
  Vec3 ts = Vec3::Zero();
  for (std::size_t i = 0; i < views1.size(); ++i)
    if (X1[i] && X2[i]) {
      const Transform X = *X1[i] * X2[i]->inverse();
      Rs += X.linear();
      ts += X.translation();
      ++out.pairs;
    }
  if (out.pairs < 3) {
    out.status = CalibStatus::InsufficientData;
    out.message = "the board is in both images of " + std::to_string(out.pairs) + " pairs: the pair's X_C1C2 needs 3 or more";
    return out;
  }
  std::array<double, 6> rig;
  to_params(make_transform(nearest_rotation(Rs), ts / out.pairs), rig.data());
  std::vector<BundleCamera> cams(2);
  const IntrinsicsResult* start[2] = {&out.cam1, &out.cam2};
  for (int c = 0; c < 2; ++c) {
    const PinholeCamera& p = start[c]->camera;
    const double k[5] = {p.intr.fx, p.intr.fy, p.intr.skew, p.intr.cx, p.intr.cy};
    const double d[5] = {p.dist.k1, p.dist.k2, p.dist.p1, p.dist.p2, p.dist.k3};
    std::copy(k, k + 5, cams[c].k);
    std::copy(d, d + 5, cams[c].d);
  }
  std::vector<std::array<double, 6>> poses;
  const Transform X_C1C2 = from_params(rig.data());
  for (std::size_t i = 0; i < views1.size(); ++i) {
    if (!X1[i] && !X2[i]) continue;
    poses.emplace_back();
    to_params(X1[i] ? *X1[i] : X_C1C2 * *X2[i], poses.back().data());
    cams[0].views.push_back(views1[i] ? &*views1[i] : nullptr);
    cams[1].views.push_back(views2[i] ? &*views2[i] : nullptr);
  }
  CameraBundle bundle(board, cams, poses, rig.data(), opt);
  if (!bundle.solve(out.iterations, out.message)) {
    out.status = CalibStatus::SolverFailed;
    return out;
  }
  out.rms_px = bundle.view_errors();
  bundle.standard_deviations(&out.X_C1C2_stddev);
  out.c1 = camera_of(cams[0], w1, h1);
  out.c2 = camera_of(cams[1], w2, h2);
  out.stddev1 = cams[0].stddev;
  out.stddev2 = cams[1].stddev;
  out.view_rms1 = cams[0].view_rms;
  out.view_rms2 = cams[1].view_rms;
  out.X_C1C2 = from_params(rig.data());
  out.status = CalibStatus::Ok;
  return out;
}

}  // namespace vgrip
