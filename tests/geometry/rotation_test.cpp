#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "support/random.hpp"
#include "vgrip/geometry/rotation.hpp"

using namespace vgrip;
using vgrip::test::random_rotation;

namespace {
double max_diff(const Mat3& a, const Mat3& b) { return (a - b).cwiseAbs().maxCoeff(); }
constexpr double kDeg = M_PI / 180.0;
}  // namespace

TEST_CASE("eq. (10) matches Rz(A) Ry(B) Rx(C) composed from Eigen axis rotations", "[geometry]") {
  const EulerZYX e{0.3, -1.1, 2.5};
  const Mat3 ref = (Eigen::AngleAxisd(e.A, Vec3::UnitZ()) * Eigen::AngleAxisd(e.B, Vec3::UnitY()) *
                    Eigen::AngleAxisd(e.C, Vec3::UnitX()))
                       .toRotationMatrix();
  CHECK(max_diff(rotation_from_euler_zyx(e), ref) < 1e-15);
}

TEST_CASE("both Euler solution sets of eq. (16) rebuild R for 10,000 random rotations", "[geometry]") {
  std::mt19937 rng(42);
  double worst = 0;
  int locks = 0;
  for (int i = 0; i < 10000; ++i) {
    const Mat3 R = random_rotation(rng);
    const EulerSolutions s = euler_zyx_from_rotation(R);
    locks += s.gimbal_lock;
    for (const EulerZYX& e : s.solutions) {
      worst = std::max(worst, max_diff(rotation_from_euler_zyx(e), R));
      REQUIRE(std::abs(e.A) <= M_PI);
      REQUIRE(std::abs(e.B) <= M_PI);
      REQUIRE(std::abs(e.C) <= M_PI);
    }
    REQUIRE(std::abs(s.solutions[0].B) <= M_PI / 2);
    // The two sets differ: B1 = pi - B2 (wrapped).
    REQUIRE(std::abs(wrap_angle(s.solutions[0].B + s.solutions[1].B - M_PI)) < 1e-12);
  }
  CHECK(worst <= 1e-12);
  CHECK(locks == 0);
}

TEST_CASE("Euler angles survive a round trip inside the principal range", "[geometry]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> a(-M_PI + 1e-3, M_PI - 1e-3), b(-M_PI / 2 + 1e-3, M_PI / 2 - 1e-3);
  for (int i = 0; i < 1000; ++i) {
    const EulerZYX e{a(rng), b(rng), a(rng)};
    const EulerZYX r = euler_zyx_from_rotation(rotation_from_euler_zyx(e)).solutions[0];
    REQUIRE(std::abs(wrap_angle(r.A - e.A)) < 1e-9);
    REQUIRE(std::abs(r.B - e.B) < 1e-9);
    REQUIRE(std::abs(wrap_angle(r.C - e.C)) < 1e-9);
  }
}

TEST_CASE("gimbal lock at B = +-90 deg is reported and both sets still rebuild R", "[geometry]") {
  for (double B : {M_PI / 2, -M_PI / 2}) {
    for (double A : {-2.0, 0.0, 0.4, 3.0}) {
      for (double C : {-1.0, 0.0, 0.7}) {
        const Mat3 R = rotation_from_euler_zyx({A, B, C});
        const EulerSolutions s = euler_zyx_from_rotation(R);
        REQUIRE(s.gimbal_lock);
        for (const EulerZYX& e : s.solutions) {
          REQUIRE(std::isfinite(e.A));
          REQUIRE(std::isfinite(e.C));
          CHECK(std::abs(e.B - B) < 1e-12);
          CHECK(max_diff(rotation_from_euler_zyx(e), R) < 1e-12);
        }
        CHECK(s.solutions[0].C == 0.0);
        CHECK(s.solutions[1].A == 0.0);
      }
    }
  }
  // Just off the lock: not reported, still exact.
  const Mat3 R = rotation_from_euler_zyx({0.3, M_PI / 2 - 1e-6, 0.2});
  const EulerSolutions s = euler_zyx_from_rotation(R);
  CHECK_FALSE(s.gimbal_lock);
  for (const EulerZYX& e : s.solutions) CHECK(max_diff(rotation_from_euler_zyx(e), R) < 1e-12);
}

TEST_CASE("Euler conversion rejects non-rotations and NaN", "[geometry]") {
  Mat3 R = Mat3::Identity();
  R(0, 0) = 1.01;
  CHECK_THROWS_AS(euler_zyx_from_rotation(R), std::invalid_argument);
  CHECK_THROWS_AS(euler_zyx_from_rotation(-Mat3::Identity()), std::invalid_argument);  // det -1
  R = Mat3::Identity();
  R(1, 2) = NAN;
  CHECK_THROWS_AS(euler_zyx_from_rotation(R), std::invalid_argument);
  CHECK_THROWS_AS(rotation_from_euler_zyx({NAN, 0, 0}), std::invalid_argument);
  CHECK_THROWS_WITH(quat_from_rotation(2 * Mat3::Identity()), Catch::Contains("not a rotation"));
}

TEST_CASE("quaternion product matches the P and P-bar matrices of section 2.2", "[geometry]") {
  std::mt19937 rng(3);
  std::normal_distribution<double> n;
  for (int i = 0; i < 100; ++i) {
    const Quaternion p{n(rng), n(rng), n(rng), n(rng)}, q{n(rng), n(rng), n(rng), n(rng)};
    CHECK(((p * q).wxyz() - quat_left_matrix(p) * q.wxyz()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(((q * p).wxyz() - quat_right_matrix(p) * q.wxyz()).cwiseAbs().maxCoeff() < 1e-12);
    // Against Eigen's Hamilton product (Eigen stores x, y, z, w).
    const Eigen::Quaterniond ep(p.w, p.x, p.y, p.z), eq(q.w, q.x, q.y, q.z);
    const Eigen::Quaterniond epq = ep * eq;
    CHECK(((p * q).wxyz() - Eigen::Vector4d(epq.w(), epq.x(), epq.y(), epq.z())).cwiseAbs().maxCoeff() < 1e-12);
    // Unit p: P and P-bar are orthonormal and Pbar^T P has R in its lower-right block.
    const Quaternion u = p.normalized();
    const Eigen::Matrix4d P = quat_left_matrix(u), Pb = quat_right_matrix(u);
    CHECK((P.transpose() * P - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(((Pb.transpose() * P).bottomRightCorner<3, 3>() - rotation_from_quat(u)).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(std::abs((u * u.conjugate()).w - 1.0) < 1e-12);
  }
}

TEST_CASE("p q p* rotates a vector like the rotation matrix", "[geometry]") {
  std::mt19937 rng(5);
  std::normal_distribution<double> n;
  for (int i = 0; i < 100; ++i) {
    const Quaternion p = Quaternion{n(rng), n(rng), n(rng), n(rng)}.normalized();
    const Vec3 v(n(rng), n(rng), n(rng));
    CHECK((quat_rotate(p, v) - rotation_from_quat(p) * v).norm() < 1e-12);
  }
}

TEST_CASE("quaternion <-> R round trips, near 0 and near 180 deg", "[geometry]") {
  std::mt19937 rng(11);
  std::normal_distribution<double> n;
  std::vector<double> angles = {0.0, 1e-12, 1e-8, 1e-4, 0.5, 2.0, M_PI - 1e-4, M_PI - 1e-8, M_PI - 1e-12, M_PI};
  for (int i = 0; i < 300; ++i) {
    const Vec3 axis = Vec3(n(rng), n(rng), n(rng)).normalized();
    const double th = angles[i % angles.size()];
    const Mat3 R = Eigen::AngleAxisd(th, axis).toRotationMatrix();
    const Quaternion q = quat_from_rotation(R);
    CHECK(std::abs(q.norm() - 1.0) < 1e-14);
    CHECK(q.w >= 0);
    CHECK(max_diff(rotation_from_quat(q), R) < 1e-14);
    // Same rotation as Eigen's own conversion (up to sign).
    const Eigen::Quaterniond e(R);
    const double d = std::abs(q.w * e.w() + q.x * e.x() + q.y * e.y() + q.z * e.z());
    CHECK(d == Approx(1.0).margin(1e-12));
    // Axis-angle: log recovers the angle and axis.
    const Vec3 w = rotation_log(R);
    CHECK(std::abs(w.norm() - th) < 1e-9);
    CHECK(max_diff(rotation_exp(w), R) < 1e-14);
  }
}

TEST_CASE("quaternion normalisation rejects zero and NaN", "[geometry]") {
  CHECK_THROWS_AS(Quaternion({0, 0, 0, 0}).normalized(), std::invalid_argument);
  CHECK_THROWS_AS(rotation_from_quat({NAN, 0, 0, 1}), std::invalid_argument);
}

TEST_CASE("slerp runs on the short arc at constant rate", "[geometry]") {
  const Quaternion a = quat_from_rotation(Mat3::Identity());
  const Quaternion b = quat_from_rotation(Eigen::AngleAxisd(2.0, Vec3::UnitZ()).toRotationMatrix());
  const Quaternion bneg{-b.w, -b.x, -b.y, -b.z};
  for (double t : {0.0, 0.25, 0.5, 1.0}) {
    const Mat3 R = rotation_from_quat(slerp(a, bneg, t));
    CHECK(max_diff(R, Eigen::AngleAxisd(2.0 * t, Vec3::UnitZ()).toRotationMatrix()) < 1e-12);
  }
  CHECK(wrap_angle(3 * M_PI) == Approx(M_PI));
  CHECK(wrap_angle(-M_PI) == Approx(M_PI));
  CHECK(wrap_angle(90 * kDeg) == Approx(M_PI / 2));
}
