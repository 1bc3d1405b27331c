#include <catch2/catch.hpp>
#include <random>

#include "support/random.hpp"
#include "vgrip/geometry/se3.hpp"

using namespace vgrip;
using vgrip::test::max_abs_diff;
using vgrip::test::random_transform;

TEST_CASE("X * X^-1 = I and compositions cancel inner frames", "[geometry]") {
  std::mt19937 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Transform X_AB = random_transform(rng), X_BC = random_transform(rng);
    CHECK(max_abs_diff(X_AB * X_AB.inverse(), Transform::Identity()) < 1e-14);
    const Transform X_AC = X_AB * X_BC;
    const Vec3 p_C(0.1, -0.2, 0.3);
    CHECK((X_AC * p_C - X_AB * (X_BC * p_C)).norm() < 1e-14);
    CHECK(max_abs_diff(X_AB.inverse() * X_AC, X_BC) < 1e-13);  // the loop closure of section 2.2
  }
}

TEST_CASE("row-major 16 numbers round trip, and non-rigid matrices are refused", "[geometry]") {
  std::mt19937 rng(2);
  const Transform X = random_transform(rng);
  double m[16];
  transform_to_row_major(X, m);
  CHECK(m[3] == X.translation().x());
  CHECK(max_abs_diff(transform_from_row_major(m), X) == 0.0);
  double scaled[16] = {2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  CHECK_THROWS_AS(transform_from_row_major(scaled), std::invalid_argument);
  double lastrow[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1};
  CHECK_THROWS_WITH(transform_from_row_major(lastrow), Catch::Contains("last row"));
  double nan[16] = {1, 0, 0, NAN, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  CHECK_THROWS_WITH(transform_from_row_major(nan), Catch::Contains("not finite"));
}

TEST_CASE("nearest_rotation projects a perturbed matrix back onto SO(3)", "[geometry]") {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 1e-3);
  const Mat3 R = random_transform(rng).linear();
  Mat3 M = R;
  for (int i = 0; i < 9; ++i) M(i / 3, i % 3) += n(rng);
  const Mat3 Q = nearest_rotation(M);
  CHECK(is_rotation(Q, 1e-12));
  CHECK(rotation_distance(Q, R) < 5e-3);
  CHECK(rotation_distance(R, R) == Approx(0.0).margin(1e-15));
}

TEST_CASE("SE(3) exp and log are inverse, including tiny and near-pi rotations", "[geometry]") {
  std::mt19937 rng(9);
  std::normal_distribution<double> n;
  for (double scale : {0.0, 1e-10, 1e-6, 0.1, 1.0, 3.0, M_PI - 1e-6}) {
    for (int i = 0; i < 50; ++i) {
      Vec6 xi;
      xi.head<3>() = Vec3(n(rng), n(rng), n(rng));
      xi.tail<3>() = Vec3(n(rng), n(rng), n(rng)).normalized() * scale;
      const Transform X = se3_exp(xi);
      CHECK(is_rotation(X.linear(), 1e-12));
      CHECK((se3_log(X) - xi).norm() < 1e-8);
      CHECK(max_abs_diff(se3_exp(se3_log(X)), X) < 1e-12);
    }
  }
  // Pure translation twist is a translation.
  Vec6 t;
  t << 1, 2, 3, 0, 0, 0;
  CHECK((se3_exp(t).translation() - Vec3(1, 2, 3)).norm() < 1e-15);
}

TEST_CASE("screw interpolation hits both ends and its midpoint composes to the whole", "[geometry]") {
  std::mt19937 rng(12);
  const Transform A = random_transform(rng), B = random_transform(rng);
  CHECK(max_abs_diff(interpolate_screw(A, B, 0), A) < 1e-12);
  CHECK(max_abs_diff(interpolate_screw(A, B, 1), B) < 1e-12);
  const Transform M = interpolate_screw(A, B, 0.5);
  const Transform half = A.inverse() * M;
  CHECK(max_abs_diff(A * half * half, B) < 1e-11);
}
