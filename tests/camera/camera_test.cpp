#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "vgrip/camera/camera.hpp"

using namespace vgrip;

namespace {

PinholeCamera random_camera(std::mt19937& rng, bool with_skew) {
  std::uniform_real_distribution<double> f(1500, 2500), c(-20, 20), k(-0.3, 0.3), p(-2e-3, 2e-3), s(-3, 3);
  PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.intr = {f(rng), f(rng), with_skew ? s(rng) : 0.0, 320 + c(rng), 240 + c(rng)};
  cam.dist = {k(rng), 0.5 * k(rng), p(rng), p(rng), 0.2 * k(rng)};
  return cam;
}

cv::Mat dist_mat(const Distortion& d) { return (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3); }

// OpenCV's projectPoints and undistortPoints read fx, fy, cx, cy and ignore K(0,1). The oracle therefore
// runs OpenCV's distortion with an identity camera matrix and applies the full K (skew included) by hand.
Vec2 apply_K(const PinholeCamera& c, const cv::Point2d& xd) {
  return {c.intr.fx * xd.x + c.intr.skew * xd.y + c.intr.cx, c.intr.fy * xd.y + c.intr.cy};
}

}  // namespace

TEST_CASE("projection matches cv::projectPoints over random points and distortion sets", "[camera]") {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> xy(-0.12, 0.12), z(0.25, 0.6);
  double worst = 0;
  for (int cset = 0; cset < 50; ++cset) {
    const PinholeCamera cam = random_camera(rng, cset % 2 == 1);
    std::vector<cv::Point3d> pts;
    std::vector<Vec3> ours;
    for (int i = 0; i < 40; ++i) {
      const Vec3 p(xy(rng), xy(rng), z(rng));
      ours.push_back(p);
      pts.emplace_back(p.x(), p.y(), p.z());
    }
    std::vector<cv::Point2d> xd;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat::eye(3, 3, CV_64F), dist_mat(cam.dist), xd);
    for (int i = 0; i < 40; ++i) {
      const auto u = cam.project(ours[i]);
      REQUIRE(u);
      worst = std::max(worst, (*u - apply_K(cam, xd[i])).norm());
    }
    if (cam.intr.skew == 0) {  // without skew OpenCV's own K path is a second, direct oracle
      const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.intr.fx, 0, cam.intr.cx, 0, cam.intr.fy, cam.intr.cy, 0, 0, 1);
      std::vector<cv::Point2d> px;
      cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist_mat(cam.dist), px);
      for (int i = 0; i < 40; ++i) worst = std::max(worst, (*cam.project(ours[i]) - Vec2(px[i].x, px[i].y)).norm());
    }
  }
  CHECK(worst <= 1e-9);
}

TEST_CASE("projection Jacobian matches central differences and OpenCV's", "[camera]") {
  std::mt19937 rng(77);
  const PinholeCamera cam = random_camera(rng, true);
  const Vec3 p(0.05, -0.03, 0.4);
  Mat23 J;
  REQUIRE(cam.project(p, &J));
  Mat23 Jn;
  const double h = 1e-7;
  for (int k = 0; k < 3; ++k) {
    Vec3 a = p, b = p;
    a[k] += h;
    b[k] -= h;
    Jn.col(k) = (*cam.project(a) - *cam.project(b)) / (2 * h);
  }
  CHECK((J - Jn).cwiseAbs().maxCoeff() < 1e-4 * J.cwiseAbs().maxCoeff());
  // OpenCV's dpdt (derivative w.r.t. translation at identity pose) is d(pixel)/d(p_C), without skew.
  PinholeCamera ns = cam;
  ns.intr.skew = 0;
  Mat23 J0;
  ns.project(p, &J0);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << ns.intr.fx, 0, ns.intr.cx, 0, ns.intr.fy, ns.intr.cy, 0, 0, 1);
  std::vector<cv::Point2d> out;
  cv::Mat jac;
  cv::projectPoints(std::vector<cv::Point3d>{{p.x(), p.y(), p.z()}}, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K,
                    dist_mat(ns.dist), out, jac);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) CHECK(J0(r, c) == Approx(jac.at<double>(r, 3 + c)).epsilon(1e-9));
}

TEST_CASE("undistortion inverts projection and agrees with cv::undistortPoints", "[camera]") {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> xy(-0.1, 0.1);
  double worst_px = 0, worst_cv_px = 0;
  for (int cset = 0; cset < 50; ++cset) {
    const PinholeCamera cam = random_camera(rng, cset % 2 == 0);
    std::vector<cv::Point2d> xd_in;
    std::vector<Vec2> truth;
    for (int i = 0; i < 40; ++i) {
      const Vec2 xn(xy(rng), xy(rng));
      truth.push_back(xn);
      const Vec2 px = cam.pixel_from_normalized(xn);
      const UndistortResult r = cam.undistort_detailed(px);
      REQUIRE(r.converged);
      worst_px = std::max(worst_px, (r.xn - xn).norm() * cam.intr.fx);
      const Vec2 xd = cam.distorted_normalized_from_pixel(px);
      xd_in.emplace_back(xd.x(), xd.y());
    }
    std::vector<cv::Point2d> cv_out;
    cv::undistortPoints(xd_in, cv_out, cv::Mat::eye(3, 3, CV_64F), dist_mat(cam.dist), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT, 200, 0));
    for (int i = 0; i < 40; ++i) {
      const Vec2 ours = *cam.undistort(cam.pixel_from_normalized(truth[i]));
      worst_cv_px = std::max(worst_cv_px, (ours - Vec2(cv_out[i].x, cv_out[i].y)).norm() * cam.intr.fx);
    }
  }
  CHECK(worst_px <= 1e-6);
  CHECK(worst_cv_px <= 1e-6);
}

TEST_CASE("undistortion reports non-convergence instead of a wrong answer", "[camera]") {
  // Strong barrel distortion folds over beyond r = 1/sqrt(3 |k1|): pixels out there have no inverse.
  PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.intr = {500, 500, 0, 320, 240};
  cam.dist = {-0.9, 0, 0, 0, 0};
  const UndistortResult r = cam.undistort_detailed(Vec2(320 + 500 * 2.0, 240));
  CHECK_FALSE(r.converged);
  CHECK(r.residual > 1e-6);
  CHECK_FALSE(cam.undistort(Vec2(320 + 500 * 2.0, 240)));
  CHECK_FALSE(cam.undistort(Vec2(NAN, 3)));
  // Inside the invertible region it converges.
  CHECK(cam.undistort_detailed(Vec2(320 + 500 * 0.3, 240)).converged);
  // A one-iteration budget is not enough for a strongly distorted point: reported as such.
  UndistortOptions tight;
  tight.max_iterations = 1;
  CHECK_FALSE(cam.undistort_detailed(Vec2(320 + 500 * 0.5, 240 + 500 * 0.2), tight).converged);
}

TEST_CASE("projection refuses points behind the camera and NaN", "[camera]") {
  PinholeCamera cam;
  cam.width = 640;
  cam.height = 480;
  cam.intr = {2160, 2160, 0, 320, 240};
  CHECK_FALSE(cam.project(Vec3(0, 0, -1)));
  CHECK_FALSE(cam.project(Vec3(0, 0, 0)));
  CHECK_THROWS_AS(cam.project(Vec3(NAN, 0, 1)), std::invalid_argument);
  CHECK_THROWS_AS(cam.project(Vec3(0, INFINITY, 1)), std::invalid_argument);
  cam.intr.fx = -1;
  CHECK_THROWS_WITH(cam.validate(), Catch::Contains("focal lengths"));
}

TEST_CASE("thin-lens camera constant, eq. (5)", "[camera]") {
  CHECK(camera_constant_thin_lens(16.0, 400.0) == Approx(16.0 * 400.0 / 384.0).epsilon(1e-15));
  CHECK(camera_constant_thin_lens(16.0, 1e12) == Approx(16.0).epsilon(1e-9));
  CHECK(camera_constant_thin_lens(16.0, 200.0) > camera_constant_thin_lens(16.0, 5000.0));
  CHECK_THROWS_AS(camera_constant_thin_lens(16.0, 16.0), std::invalid_argument);
  CHECK_THROWS_AS(camera_constant_thin_lens(16.0, 10.0), std::invalid_argument);
  CHECK_THROWS_AS(camera_constant_thin_lens(NAN, 400.0), std::invalid_argument);
}
