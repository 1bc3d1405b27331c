#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "support/random.hpp"
#include "vgrip/geometry/se3.hpp"
#include "vgrip/pose/pnp.hpp"

using namespace vgrip;
using vgrip::test::max_abs_diff;

namespace {

PinholeCamera camera() {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.intr = {2160, 2158, 0.4, 321.3, 242.1};
  c.dist = {-0.21, 0.15, 1e-3, -5e-4, 0.02};
  return c;
}

struct Scene {
  Transform X_CW;
  std::vector<Vec3> p_W;
  std::vector<Vec2> px;
};

Scene scene(std::mt19937& rng, int n, double noise_px, bool planar) {
  const PinholeCamera cam = camera();
  std::uniform_real_distribution<double> u(-0.04, 0.04), ang(-0.6, 0.6), z(0.3, 0.55);
  std::normal_distribution<double> noise(0.0, noise_px);
  Scene s;
  s.X_CW = make_transform(rotation_from_euler_zyx({ang(rng), ang(rng), ang(rng)}), Vec3(0.2 * u(rng), 0.2 * u(rng), z(rng)));
  while (static_cast<int>(s.p_W.size()) < n) {
    const Vec3 p(u(rng), u(rng), planar ? 0.0 : u(rng));
    const auto px = cam.project(s.X_CW * p);
    if (!px || !cam.in_image(*px)) continue;
    s.p_W.push_back(p);
    s.px.push_back(*px + Vec2(noise(rng), noise(rng)));
  }
  return s;
}

double rot_err(const Transform& a, const Transform& b) { return rotation_distance(a.linear(), b.linear()); }

}  // namespace

TEST_CASE("PnP recovers the pose exactly without noise, for every seed", "[pose]") {
  std::mt19937 rng(1);
  const PinholeCamera cam = camera();
  for (int trial = 0; trial < 30; ++trial) {
    for (PnpSeed seed : {PnpSeed::SqPnP, PnpSeed::EPnP, PnpSeed::Ippe}) {
      const Scene s = scene(rng, 8, 0.0, seed == PnpSeed::Ippe);
      PnpOptions o;
      o.seed = seed;
      const PnpResult r = solve_pnp(cam, s.p_W, s.px, o);
      REQUIRE(r.fit.ok());
      CHECK(max_abs_diff(r.fit.X, s.X_CW) < 1e-8);
      CHECK(r.fit.rms < 1e-6);
    }
  }
}

TEST_CASE("PnP at 0.5 px matches ground truth and cv::solvePnP, with a covariance that fits the error", "[pose]") {
  std::mt19937 rng(2);
  const PinholeCamera cam = camera();
  const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.intr.fx, 0, cam.intr.cx, 0, cam.intr.fy, cam.intr.cy, 0, 0, 1);
  PinholeCamera noskew = cam;
  noskew.intr.skew = 0;
  const cv::Mat D = (cv::Mat_<double>(1, 5) << cam.dist.k1, cam.dist.k2, cam.dist.p1, cam.dist.p2, cam.dist.k3);
  for (int n : {4, 10, 100}) {
    double chi2 = 0, t_err = 0, t_err_cv = 0;
    const int trials = 100;
    for (int trial = 0; trial < trials; ++trial) {
      const Scene s = scene(rng, n, 0.5, false);
      PnpOptions o;
      o.pixel_sigma = 0.5;
      // OpenCV reads no skew, so the comparison runs on the skew-free camera.
      std::vector<Vec2> px;
      for (const Vec3& p : s.p_W) px.push_back(*noskew.project(s.X_CW * p));
      std::normal_distribution<double> noise(0.0, 0.5);
      for (Vec2& u : px) u += Vec2(noise(rng), noise(rng));
      const PnpResult r = solve_pnp(noskew, s.p_W, px, o);
      REQUIRE(r.fit.ok());
      std::vector<cv::Point3d> obj;
      std::vector<cv::Point2d> img;
      for (int i = 0; i < n; ++i) {
        obj.emplace_back(s.p_W[i].x(), s.p_W[i].y(), s.p_W[i].z());
        img.emplace_back(px[i].x(), px[i].y());
      }
      cv::Mat rv, tv;
      cv::solvePnP(obj, img, K, D, rv, tv, false, cv::SOLVEPNP_SQPNP);
      cv::solvePnPRefineLM(obj, img, K, D, rv, tv);
      const Vec3 tcv(tv.at<double>(0), tv.at<double>(1), tv.at<double>(2));
      Transform Xcv = Transform::Identity();
      Xcv.linear() = rotation_exp(Vec3(rv.at<double>(0), rv.at<double>(1), rv.at<double>(2)));
      Xcv.translation() = tcv;
      double ccv = 0, cours = 0, ctrue = 0;
      for (int i = 0; i < n; ++i) {
        ccv += (*noskew.project(Xcv * s.p_W[i]) - px[i]).squaredNorm();
        cours += (*noskew.project(r.fit.X * s.p_W[i]) - px[i]).squaredNorm();
        ctrue += (*noskew.project(s.X_CW * s.p_W[i]) - px[i]).squaredNorm();
      }
      INFO("n=" << n << " cost cv " << ccv << " ours " << cours << " true " << ctrue);
      // Never a worse minimum than OpenCV's; where both reach the same one they agree closely. With 4 points
      // there can be several minima and OpenCV's single seed sometimes lands in a poor one.
      CHECK(cours <= ccv * (1 + 1e-6) + 1e-9);
      if (std::abs(cours - ccv) < 1e-6 * ccv + 1e-9) CHECK((r.fit.X.translation() - tcv).norm() < 1e-6);
      if (n >= 10) CHECK((r.fit.X.translation() - tcv).norm() < 1e-6);
      t_err += (r.fit.X.translation() - s.X_CW.translation()).norm();
      t_err_cv += (tcv - s.X_CW.translation()).norm();
      // Normalised error against the covariance: chi-square with 6 dof on average.
      Vec6 xi;
      const Transform D_ = s.X_CW.inverse() * r.fit.X;  // error as a right perturbation
      xi.head<3>() = D_.translation();
      xi.tail<3>() = rotation_log(D_.linear());
      chi2 += xi.dot(r.covariance.inverse() * xi);
    }
    INFO("n=" << n << " mean |t err| " << t_err / trials * 1e3 << " mm (cv " << t_err_cv / trials * 1e3
              << " mm), mean chi2 " << chi2 / trials);
    CHECK(t_err <= t_err_cv * 1.05);
    CHECK(chi2 / trials > 3.0);   // a covariance neither wildly optimistic
    CHECK(chi2 / trials < 12.0);  // nor wildly pessimistic (6 expected)
  }
  // With skew our own model is the reference: the fit still converges to the truth.
  const Scene s = scene(rng, 12, 0.0, false);
  const PnpResult r = solve_pnp(cam, s.p_W, s.px);
  CHECK(max_abs_diff(r.fit.X, s.X_CW) < 1e-8);
}

TEST_CASE("RANSAC PnP survives 30 % outliers", "[pose]") {
  std::mt19937 rng(3);
  const PinholeCamera cam = camera();
  Scene s = scene(rng, 40, 0.3, false);
  std::uniform_real_distribution<double> jump(-80, 80);
  for (int i = 0; i < 12; ++i) s.px[i] += Vec2(jump(rng) + 30, jump(rng) - 30);
  PnpOptions plain;
  const PnpResult bad = solve_pnp(cam, s.p_W, s.px, plain);
  PnpOptions o;
  o.ransac = true;
  const PnpResult r = solve_pnp(cam, s.p_W, s.px, o);
  REQUIRE(r.fit.ok());
  CHECK(r.inliers.size() >= 27);
  CHECK(r.inliers.size() <= 30);
  CHECK((r.fit.X.translation() - s.X_CW.translation()).norm() < 1e-3);
  CHECK(rot_err(r.fit.X, s.X_CW) < 2e-3);
  CHECK((bad.fit.X.translation() - s.X_CW.translation()).norm() > (r.fit.X.translation() - s.X_CW.translation()).norm());
}

TEST_CASE("PnP refuses too few, collinear, NaN and non-planar-for-IPPE input", "[pose]") {
  std::mt19937 rng(4);
  const PinholeCamera cam = camera();
  const Scene s = scene(rng, 8, 0.0, false);
  CHECK(solve_pnp(cam, {s.p_W.begin(), s.p_W.begin() + 2}, {s.px.begin(), s.px.begin() + 2}).fit.status ==
        FitStatus::TooFewPoints);
  std::vector<Vec3> line;
  for (int i = 0; i < 6; ++i) line.emplace_back(0.01 * i, 0.02 * i, 0.0);
  CHECK(solve_pnp(cam, line, {s.px.begin(), s.px.begin() + 6}).fit.status == FitStatus::Degenerate);
  std::vector<Vec2> nan = s.px;
  nan[2].x() = NAN;
  CHECK(solve_pnp(cam, s.p_W, nan).fit.status == FitStatus::InvalidInput);
  PnpOptions ippe;
  ippe.seed = PnpSeed::Ippe;
  CHECK_THAT(solve_pnp(cam, s.p_W, s.px, ippe).fit.message, Catch::Contains("coplanar"));
  CHECK(solve_pnp(cam, s.p_W, {s.px.begin(), s.px.begin() + 5}).fit.status == FitStatus::InvalidInput);
}
