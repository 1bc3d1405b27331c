#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "rig.hpp"
#include "vgrip/stereo/triangulator.hpp"

using namespace vgrip;
using vgrip::test::chapter_rig;

namespace {

struct Sample {
  Vec3 p;
  Vec2 px1, px2;
};

// Random points around the rig's focus point (depth +-10 %, +-40 mm across) that both cameras see.
std::vector<Sample> samples(const StereoRig& rig, double focus, int n, double noise_px, std::mt19937& rng) {
  std::uniform_real_distribution<double> f(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, noise_px);
  const Transform X_C2C1 = rig.X_C1C2.inverse();
  std::vector<Sample> out;
  while (static_cast<int>(out.size()) < n) {
    const Vec3 p(0.04 * f(rng), 0.04 * f(rng), focus * (1.0 + 0.1 * f(rng)));
    const auto a = rig.c1.project(p), b = rig.c2.project(X_C2C1 * p);
    if (!a || !b || !rig.c1.in_image(*a) || !rig.c2.in_image(*b)) continue;
    out.push_back({p, *a + Vec2(noise(rng), noise(rng)), *b + Vec2(noise(rng), noise(rng))});
  }
  return out;
}

cv::Mat P_C2C1(const StereoRig& rig) {
  const Transform X = rig.X_C1C2.inverse();
  cv::Mat P(3, 4, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) P.at<double>(r, c) = X.linear()(r, c);
    P.at<double>(r, 3) = X.translation()[r];
  }
  return P;
}

}  // namespace

TEST_CASE("all triangulation methods are exact on noise-free matches", "[stereo]") {
  std::mt19937 rng(1);
  for (double baseline : {0.22, 0.33, 0.45}) {
    const StereoRig rig = chapter_rig(baseline);
    const StereoTriangulator tri(rig);
    for (const Sample& s : samples(rig, 0.4, 200, 0.0, rng)) {
      for (auto m : {TriangulationMethod::Linear, TriangulationMethod::Midpoint, TriangulationMethod::Optimal}) {
        TriangulationOptions o;
        o.method = m;
        const Triangulation t = tri.from_pixels(s.px1, s.px2, o);
        REQUIRE(t.ok());
        CHECK((t.p_C1 - s.p).norm() < 1e-9);
        CHECK(t.reproj_err_px[0] < 1e-6);
        CHECK(t.reproj_err_px[1] < 1e-6);
        CHECK(t.depth[0] == Approx(s.p.z()).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE("triangulation agrees with cv::triangulatePoints and ground truth at 0.5 px noise", "[stereo]") {
  std::mt19937 rng(2);
  for (double baseline : {0.22, 0.33, 0.45})
  for (double depth : {0.25, 0.4, 0.6}) {
    const StereoRig rig = chapter_rig(baseline, depth);
    const StereoTriangulator tri(rig);
    const std::vector<Sample> ss = samples(rig, depth, 300, 0.5, rng);
    std::vector<cv::Point2d> n1, n2;
    for (const Sample& s : ss) {
      const Vec2 a = *rig.c1.undistort(s.px1), b = *rig.c2.undistort(s.px2);
      n1.emplace_back(a.x(), a.y());
      n2.emplace_back(b.x(), b.y());
    }
    cv::Mat X;
    cv::triangulatePoints(cv::Mat::eye(3, 4, CV_64F), P_C2C1(rig), n1, n2, X);
    double se_opt = 0, se_lin = 0, se_mid = 0, se_cv = 0, max_diff_cv = 0, crb = 0;
    for (std::size_t i = 0; i < ss.size(); ++i) {
      const Vec3 pcv = Vec3(X.at<double>(0, i), X.at<double>(1, i), X.at<double>(2, i)) / X.at<double>(3, i);
      TriangulationOptions o;
      const Triangulation opt = tri.from_pixels(ss[i].px1, ss[i].px2, o);
      o.method = TriangulationMethod::Linear;
      const Triangulation lin = tri.from_pixels(ss[i].px1, ss[i].px2, o);
      o.method = TriangulationMethod::Midpoint;
      const Triangulation mid = tri.from_pixels(ss[i].px1, ss[i].px2, o);
      crb += triangulation_covariance(rig, ss[i].p, 0.5).trace();
      REQUIRE(opt.ok());
      REQUIRE(lin.ok());
      REQUIRE(mid.ok());
      se_opt += (opt.p_C1 - ss[i].p).squaredNorm();
      se_lin += (lin.p_C1 - ss[i].p).squaredNorm();
      se_mid += (mid.p_C1 - ss[i].p).squaredNorm();
      se_cv += (pcv - ss[i].p).squaredNorm();
      // OpenCV's DLT and the optimal method solve nearly the same problem: they agree to a fraction of the error.
      max_diff_cv = std::max(max_diff_cv, (opt.p_C1 - pcv).norm());
    }
    const double n = static_cast<double>(ss.size());
    const double rms_opt = std::sqrt(se_opt / n), rms_cv = std::sqrt(se_cv / n), rms_mid = std::sqrt(se_mid / n),
                 rms_lin = std::sqrt(se_lin / n);
    const double rms_crb = std::sqrt(crb / n);
    INFO("baseline " << baseline << " depth " << depth << ": Cramer-Rao " << rms_crb * 1e3 << " mm, rms opt " << rms_opt * 1e3 << " mm, mid " << rms_mid * 1e3 << " mm, lin "
                     << rms_lin * 1e3 << " mm, cv " << rms_cv * 1e3 << " mm, max |opt - cv| " << max_diff_cv * 1e3
                     << " mm");
    // The optimal method reaches the first-order (Cramer-Rao) error of the rig within sampling noise.
    CHECK(rms_opt < 1.1 * rms_crb);
    CHECK(rms_opt < 1.0e-3);
    CHECK(rms_opt <= rms_cv * 1.02);   // optimal is at least as good as OpenCV's DLT
    CHECK(rms_opt <= rms_lin * 1.02);  // and as eq. (14) with the point on ray 1
    CHECK(max_diff_cv < 0.2e-3);
  }
}

TEST_CASE("the optimal correction puts both points on the epipolar constraint", "[stereo]") {
  std::mt19937 rng(3);
  const StereoRig rig = chapter_rig(0.33);
  const StereoTriangulator tri(rig);
  for (const Sample& s : samples(rig, 0.4, 100, 1.0, rng)) {
    const Triangulation t = tri.from_pixels(s.px1, s.px2);
    REQUIRE(t.ok());
    // Reprojecting the result gives a pair with zero epipolar error.
    const Vec2 u1 = *rig.c1.project(t.p_C1), u2 = *rig.c2.project(rig.X_C1C2.inverse() * t.p_C1);
    CHECK(*epipolar_error(rig, u1, u2) < 1e-6);
    // The total correction equals the Sampson distance to first order.
    const double sampson = *epipolar_error(rig, s.px1, s.px2);
    const double moved = std::hypot(t.reproj_err_px[0], t.reproj_err_px[1]);
    CHECK(moved == Approx(sampson).epsilon(0.1).margin(0.02));
  }
}

TEST_CASE("parallel rays, points behind the cameras and NaN give a status, not a point", "[stereo]") {
  StereoRig rig = chapter_rig(0.22, 0.4, false);
  rig.X_C1C2.linear().setIdentity();  // parallel axes
  const StereoTriangulator tri(rig);
  // A point at infinity: same pixel offset in both images.
  const Triangulation far = tri.from_normalized(Vec2(0.01, 0.02), Vec2(0.01, 0.02));
  CHECK(far.status == TriangulationStatus::ParallelRays);
  // Rays that diverge meet behind the cameras.
  const Triangulation behind = tri.from_normalized(Vec2(-0.05, 0.0), Vec2(0.05, 0.0));
  CHECK(behind.status == TriangulationStatus::BehindCamera);
  CHECK(tri.from_pixels(Vec2(NAN, 1), Vec2(2, 3)).status == TriangulationStatus::InvalidInput);
  CHECK(tri.from_pixels(Vec2(INFINITY, 1), Vec2(2, 3)).status == TriangulationStatus::InvalidInput);
  // An undistortable pixel is reported as such.
  StereoRig strong = chapter_rig(0.22);
  strong.c1.dist = {-0.9, 0, 0, 0, 0};
  strong.c1.intr.fx = strong.c1.intr.fy = 300;
  CHECK(StereoTriangulator(strong).from_pixels(Vec2(320 + 600, 240), Vec2(300, 240)).status ==
        TriangulationStatus::UndistortFailed);
  // A rig without a baseline cannot triangulate at all.
  StereoRig zero = chapter_rig(0.22);
  zero.X_C1C2.translation().setZero();
  CHECK_THROWS_AS(StereoTriangulator(zero), std::invalid_argument);
}
