#include <catch2/catch.hpp>
#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "support/random.hpp"
#include "vgrip/pose/absolute_orientation.hpp"

using namespace vgrip;
using vgrip::test::max_abs_diff;
using vgrip::test::random_transform;

namespace {
std::vector<Vec3> cloud(std::mt19937& rng, int n, double size = 0.1) {
  std::uniform_real_distribution<double> u(-size, size);
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), u(rng));
  return p;
}
const AbsoluteOrientationMethod kAll[] = {AbsoluteOrientationMethod::Horn, AbsoluteOrientationMethod::Svd,
                                          AbsoluteOrientationMethod::ThreePoint};
}  // namespace

TEST_CASE("every absolute orientation method recovers X_AB exactly from noise-free points", "[pose]") {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    Transform X_AB = random_transform(rng);
    if (trial % 10 == 0) X_AB.linear().setIdentity();  // no rotation
    if (trial % 10 == 1) X_AB.linear() = Eigen::AngleAxisd(M_PI, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    if (trial % 10 == 2) X_AB.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitZ()).toRotationMatrix();
    const std::vector<Vec3> p_B = cloud(rng, 3 + trial % 8);
    std::vector<Vec3> p_A;
    for (const Vec3& p : p_B) p_A.push_back(X_AB * p);
    for (AbsoluteOrientationMethod m : kAll) {
      AbsoluteOrientationOptions o;
      o.method = m;
      const PoseFit f = absolute_orientation(p_A, p_B, o);
      REQUIRE(f.ok());
      CHECK(max_abs_diff(f.X, X_AB) < 1e-10);
      CHECK(f.rms < 1e-10);
      CHECK(is_rotation(f.X.linear(), 1e-12));
    }
  }
}

TEST_CASE("Horn and SVD agree with Eigen::umeyama and cv::estimateAffine3D and beat the 3-point form under noise", "[pose]") {
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0.0, 0.3e-3);
  double err_horn = 0, err_3pt = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Transform X_AB = random_transform(rng);
    const std::vector<Vec3> p_B = cloud(rng, 10);
    std::vector<Vec3> p_A;
    Eigen::Matrix3Xd A(3, 10), B(3, 10);
    for (int i = 0; i < 10; ++i) {
      p_A.push_back(X_AB * p_B[i] + Vec3(noise(rng), noise(rng), noise(rng)));
      A.col(i) = p_A[i];
      B.col(i) = p_B[i];
    }
    Transform U;
    U.matrix() = Eigen::umeyama(B, A, false);
    std::vector<cv::Point3d> ca, cb;
    for (int i = 0; i < 10; ++i) {
      ca.emplace_back(p_A[i].x(), p_A[i].y(), p_A[i].z());
      cb.emplace_back(p_B[i].x(), p_B[i].y(), p_B[i].z());
    }
    const cv::Mat Acv = cv::estimateAffine3D(cb, ca);  // OpenCV's rigid Umeyama
    Transform C = Transform::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) C.matrix()(r, c) = Acv.at<double>(r, c);
    AbsoluteOrientationOptions o;
    const PoseFit horn = absolute_orientation(p_A, p_B, o);
    o.method = AbsoluteOrientationMethod::Svd;
    const PoseFit svd = absolute_orientation(p_A, p_B, o);
    o.method = AbsoluteOrientationMethod::ThreePoint;
    const PoseFit three = absolute_orientation(p_A, p_B, o);
    REQUIRE(horn.ok());
    REQUIRE(svd.ok());
    REQUIRE(three.ok());
    CHECK(max_abs_diff(horn.X, U) < 1e-9);
    CHECK(max_abs_diff(horn.X, C) < 1e-9);
    CHECK(max_abs_diff(svd.X, U) < 1e-9);
    err_horn += (horn.X.translation() - X_AB.translation()).norm() + rotation_distance(horn.X.linear(), X_AB.linear());
    err_3pt += (three.X.translation() - X_AB.translation()).norm() + rotation_distance(three.X.linear(), X_AB.linear());
    CHECK(horn.rms < 1e-3);
  }
  INFO("mean error horn " << err_horn / 200 << ", three-point " << err_3pt / 200);
  CHECK(err_horn < err_3pt);
}

TEST_CASE("SVD fit applies the reflection fix on a planar set", "[pose]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  std::vector<Vec3> p_B;
  for (int i = 0; i < 6; ++i) p_B.emplace_back(u(rng), u(rng), 0.0);  // planar: a reflection fits equally well
  const Transform X_AB = random_transform(rng);
  std::vector<Vec3> p_A;
  for (const Vec3& p : p_B) p_A.push_back(X_AB * p);
  AbsoluteOrientationOptions o;
  o.method = AbsoluteOrientationMethod::Svd;
  const PoseFit f = absolute_orientation(p_A, p_B, o);
  REQUIRE(f.ok());
  CHECK(f.X.linear().determinant() == Approx(1.0));
  CHECK(max_abs_diff(f.X, X_AB) < 1e-10);
}

TEST_CASE("too few, collinear, coincident, NaN and mismatched point sets give a status", "[pose]") {
  const std::vector<Vec3> two = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  for (AbsoluteOrientationMethod m : kAll) {
    AbsoluteOrientationOptions o;
    o.method = m;
    CHECK(absolute_orientation(two, two, o).status == FitStatus::TooFewPoints);
    const std::vector<Vec3> line = {Vec3(0, 0, 0), Vec3(0.1, 0.1, 0), Vec3(0.2, 0.2, 0), Vec3(0.3, 0.3, 0)};
    const PoseFit c = absolute_orientation(line, line, o);
    CHECK(c.status == FitStatus::Degenerate);
    CHECK_THAT(c.message, Catch::Contains("collinear"));
    const std::vector<Vec3> same(4, Vec3(0.1, 0.2, 0.3));
    CHECK(absolute_orientation(same, same, o).status == FitStatus::Degenerate);
    std::vector<Vec3> nan = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, NAN, 0)};
    CHECK(absolute_orientation(nan, nan, o).status == FitStatus::InvalidInput);
    const std::vector<Vec3> three = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
    CHECK(absolute_orientation(three, {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)}, o).status ==
          FitStatus::InvalidInput);
  }
}
