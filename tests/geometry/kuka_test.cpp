#include <catch2/catch.hpp>
#include <cmath>

#include "vgrip/geometry/kuka.hpp"

using namespace vgrip;

TEST_CASE("KUKA frame text parses to SI and formats back", "[geometry]") {
  const KukaFrame f = parse_kuka_frame("{X 1200.5, Y -30, Z 850, A 90, B 0, C 180}");
  CHECK(f.x_mm == 1200.5);
  CHECK(f.y_mm == -30);
  CHECK(f.c_deg == 180);
  const Transform X = transform_from_kuka(f);
  CHECK((X.translation() - Vec3(1.2005, -0.03, 0.85)).norm() < 1e-15);
  // A = 90 about Z then C = 180 about X: x -> y, y -> z... check columns directly.
  CHECK((X.linear().col(0) - Vec3(0, 1, 0)).norm() < 1e-15);
  CHECK((X.linear().col(2) - Vec3(0, 0, -1)).norm() < 1e-15);
  CHECK(format_kuka_frame(f) == "{X 1200.5, Y -30, Z 850, A 90, B 0, C 180}");
  const KukaFrame g = kuka_from_transform(X);
  CHECK(g.x_mm == Approx(1200.5).margin(1e-9));
  CHECK(g.a_deg == Approx(90).margin(1e-9));
  CHECK(std::abs(g.c_deg) == Approx(180).margin(1e-9));
}

TEST_CASE("KUKA parser accepts prefixes, any key order, case and E6POS extras", "[geometry]") {
  const KukaFrame f = parse_kuka_frame("E6POS: {c 3, b 2, a 1, z -1e2, y 0.5, x 7, S 6, T 27, E1 0}");
  CHECK(f.x_mm == 7);
  CHECK(f.z_mm == -100);
  CHECK(f.a_deg == 1);
  CHECK(f.c_deg == 3);
  CHECK(parse_kuka_frame("FRAME {X 1,Y 2,Z 3,A 4,B 5,C 6}").b_deg == 5);
}

TEST_CASE("malformed KUKA frames are refused with a message naming the problem", "[geometry]") {
  CHECK_THROWS_WITH(parse_kuka_frame("{X 1, Y 2, Z 3, A 4, B 5}"), Catch::Contains("key C is missing"));
  CHECK_THROWS_WITH(parse_kuka_frame("{X 1, Y 2, Z 3, A 4, B 5, C 6, X 2}"), Catch::Contains("X given twice"));
  CHECK_THROWS_WITH(parse_kuka_frame("{X 1, Y 2, Z 3, A 4, B 5, C abc}"), Catch::Contains("not a number"));
  CHECK_THROWS_WITH(parse_kuka_frame("{X 1, Y 2, Z 3, A 4, B 5, Q 6}"), Catch::Contains("unknown key Q"));
  CHECK_THROWS_WITH(parse_kuka_frame("X 1, Y 2"), Catch::Contains("brace"));
  CHECK_THROWS_WITH(parse_kuka_frame("{X 1, Y 2, Z 3, A 4, B 5, C nan}"), Catch::Contains("not finite"));
  CHECK_THROWS_WITH(parse_kuka_frame("{X 1, Y 2, Z 3, A 4, B 5, C 6} trailing"), Catch::Contains("after"));
  CHECK_THROWS_WITH(parse_kuka_frame("{X 1 2, Y 2, Z 3, A 4, B 5, C 6}"), Catch::Contains("more than"));
  CHECK_THROWS_WITH(parse_kuka_frame("{X 1,, Y 2, Z 3, A 4, B 5, C 6}"), Catch::Contains("empty entry"));
  CHECK_THROWS_AS(parse_kuka_frame("bad-prefix! {X 1, Y 2, Z 3, A 4, B 5, C 6}"), std::invalid_argument);
}

TEST_CASE("KUKA output at gimbal lock reports it", "[geometry]") {
  bool lock = false;
  kuka_from_transform(transform_from_kuka({0, 0, 0, 30, 90, 0}), &lock);
  CHECK(lock);
  kuka_from_transform(transform_from_kuka({0, 0, 0, 30, 45, 0}), &lock);
  CHECK_FALSE(lock);
}
