#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "rig.hpp"
#include "vgrip/stereo/epipolar_monitor.hpp"
#include "vgrip/stereo/stereo.hpp"

using namespace vgrip;
using vgrip::test::chapter_rig;

TEST_CASE("F from the calibrated rig satisfies u2^T F u1 = 0 and matches OpenCV's eight-point F", "[stereo]") {
  const StereoRig rig = chapter_rig(0.33);
  const Mat3 F = fundamental_matrix(rig);
  const Mat3 E = essential_matrix(rig.X_C1C2);
  // E has two equal singular values and one zero.
  Eigen::JacobiSVD<Mat3> svd(E);
  CHECK(svd.singularValues()[0] == Approx(svd.singularValues()[1]).epsilon(1e-12));
  CHECK(svd.singularValues()[2] < 1e-12);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> xy(-0.05, 0.05), z(0.3, 0.6);
  std::vector<cv::Point2d> a, b;
  const Transform X_C2C1 = rig.X_C1C2.inverse();
  for (int i = 0; i < 50; ++i) {
    const Vec3 p(0.16 + xy(rng), xy(rng), z(rng));
    const Vec2 u1 = *undistorted_pixel(rig.c1, *rig.c1.project(p));
    const Vec2 u2 = *undistorted_pixel(rig.c2, *rig.c2.project(X_C2C1 * p));
    CHECK(std::abs(Eigen::Vector3d(u2.x(), u2.y(), 1).dot(F * Eigen::Vector3d(u1.x(), u1.y(), 1))) < 1e-9);
    CHECK(sampson_distance(F, u1, u2) < 1e-9);
    const Eigen::Vector3d l = epipolar_line(F, u1);
    CHECK(std::abs(l.x() * u2.x() + l.y() * u2.y() + l.z()) < 1e-8);
    a.emplace_back(u1.x(), u1.y());
    b.emplace_back(u2.x(), u2.y());
  }
  cv::Mat Fcv = cv::findFundamentalMat(a, b, cv::FM_8POINT);
  Mat3 Fc;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Fc(r, c) = Fcv.at<double>(r, c);
  const Mat3 Fn = F / F.norm(), Fcn = Fc / Fc.norm();
  CHECK(std::min((Fn - Fcn).norm(), (Fn + Fcn).norm()) < 1e-4);
}

TEST_CASE("Sampson distance equals the pixel offset of a match moved across its epipolar line", "[stereo]") {
  const StereoRig rig = chapter_rig(0.22, 0.4, false);
  const Mat3 F = fundamental_matrix(rig);
  const Vec3 p(0.1, 0.01, 0.4);
  const Vec2 u1 = *rig.c1.project(p), u2 = *rig.c2.project(rig.X_C1C2.inverse() * p);
  const Eigen::Vector3d l = epipolar_line(F, u1);
  const Vec2 normal(l.x(), l.y());
  // Moving u2 by d along the line normal: the distance to the line is d; Sampson splits it over
  // both images, about d / sqrt(2) when both line gradients are equal.
  const double d = 2.0;
  const double s = sampson_distance(F, u1, u2 + d * normal);
  CHECK(s > 0.5 * d);
  CHECK(s < d + 1e-9);
  CHECK(std::abs((*epipolar_error(rig, *rig.c1.project(p), *rig.c2.project(rig.X_C1C2.inverse() * p)))) < 1e-9);
}

TEST_CASE("epipolar monitor raises recalibration when the bad fraction exceeds the rate", "[stereo]") {
  EpipolarMonitorConfig cfg;
  cfg.window = 100;
  cfg.min_samples = 50;
  cfg.threshold_px = 1.0;
  cfg.max_bad_fraction = 0.1;
  EpipolarMonitor m(cfg);
  std::mt19937 rng(5);
  std::normal_distribution<double> good(0.0, 0.2);
  for (int i = 0; i < 40; ++i) m.add(5.0);  // bad, but fewer than min_samples
  CHECK_FALSE(m.health().recalibration_needed);
  for (int i = 0; i < 100; ++i) m.add(std::abs(good(rng)));  // window now all good
  EpipolarHealth h = m.health();
  CHECK(h.samples == 100);
  CHECK(h.bad == 0);
  CHECK_FALSE(h.recalibration_needed);
  CHECK(h.median_error_px < 0.3);
  // The rig is knocked: a quarter of matches are off by several pixels.
  for (int i = 0; i < 100; ++i) m.add(i % 4 == 0 ? 3.0 : std::abs(good(rng)));
  h = m.health();
  CHECK(h.bad == 25);
  CHECK(h.bad_fraction == Approx(0.25));
  CHECK(h.recalibration_needed);
  m.reset();
  CHECK(m.health().samples == 0);
  m.add(NAN);  // counts as bad, never crashes
  CHECK(m.health().bad == 1);
  cfg.min_samples = 200;
  CHECK_THROWS_AS(EpipolarMonitor(cfg), std::invalid_argument);
}

TEST_CASE("a rig whose calibration drifted is caught by the monitor on its epipolar errors", "[stereo]") {
  const StereoRig rig = chapter_rig(0.33);
  StereoRig drifted = rig;  // camera 2 knocked by 0.1 deg about its x axis
  drifted.X_C1C2.linear() = rig.X_C1C2.linear() * Eigen::AngleAxisd(0.1 * M_PI / 180, Vec3::UnitX()).toRotationMatrix();
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> xy(-0.04, 0.04), z(0.3, 0.6);
  std::normal_distribution<double> noise(0.0, 0.3);
  EpipolarMonitor ok_monitor, drift_monitor;
  const Transform X_C2C1 = rig.X_C1C2.inverse(), X_C2C1d = drifted.X_C1C2.inverse();
  for (int i = 0; i < 500; ++i) {
    const Vec3 p(0.2 + xy(rng), xy(rng), z(rng));
    const Vec2 n1(noise(rng), noise(rng)), n2(noise(rng), noise(rng));
    const Vec2 a = *rig.c1.project(p) + n1;
    // The calibrated model is `rig`; the world the cameras see is `drifted` in the second monitor.
    ok_monitor.add(*epipolar_error(rig, a, *rig.c2.project(X_C2C1 * p) + n2));
    drift_monitor.add(*epipolar_error(rig, a, *drifted.c2.project(X_C2C1d * p) + n2));
  }
  CHECK_FALSE(ok_monitor.health().recalibration_needed);
  CHECK(drift_monitor.health().recalibration_needed);
}
