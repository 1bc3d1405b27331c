#include <catch2/catch.hpp>
#include <cmath>

#include "vgrip/robot/envelope.hpp"

using namespace vgrip;

TEST_CASE("the envelope: the TCP box, speed limits asked for, a TRACK target's own speed", "[robot]") {
  Envelope e;
  e.tcp_min = Vec3(0.5, -1.0, 0.4);
  e.tcp_max = Vec3(1.5, 1.0, 1.6);
  e.max_speed_mps = 1.0;
  e.max_angular_speed_rps = 2.0;
  e.max_joint_speed_frac = 0.8;
  REQUIRE_NOTHROW(e.validate());
  CHECK(e.tcp_violation(Vec3(1.0, 0.0, 1.0)).empty());
  CHECK(e.tcp_violation(Vec3(0.5, -1.0, 0.4)).empty());  // the bounds belong to it
  CHECK_THAT(e.tcp_violation(Vec3(1.0, 0.0, 0.39)), Catch::Contains("z = 0.390 m below"));
  CHECK_THAT(e.tcp_violation(Vec3(1.6, 0.0, 1.0)), Catch::Contains("x = 1.600 m above"));
  CHECK_THAT(e.tcp_violation(Vec3(1.0, -1.2, 1.0)), Catch::Contains("y = -1.200 m below"));
  CHECK_FALSE(e.tcp_violation(Vec3(NAN, 0, 1)).empty());

  ArmCommand c;
  c.mode = ArmMode::Hold;
  c.lin.v = 50;  // HOLD and STOP are always allowed, whatever they carry
  CHECK(e.speed_violation(c).empty());
  c.mode = ArmMode::Stop;
  CHECK(e.speed_violation(c).empty());
  c = ArmCommand{};
  c.mode = ArmMode::Ptp;
  c.speed_fraction = 0.8;
  CHECK(e.speed_violation(c).empty());
  c.speed_fraction = 0.81;
  CHECK_THAT(e.speed_violation(c), Catch::Contains("PTP speed fraction"));
  c = ArmCommand{};
  c.mode = ArmMode::Lin;
  c.lin.v = 1.0;
  c.lin.w = 2.0;
  CHECK(e.speed_violation(c).empty());
  c.lin.v = 1.01;
  CHECK_THAT(e.speed_violation(c), Catch::Contains("TCP speed limit"));
  c.lin.v = 1.0;
  c.lin.w = NAN;
  CHECK_THAT(e.speed_violation(c), Catch::Contains("angular"));
  c = ArmCommand{};
  c.mode = ArmMode::Track;
  c.lin.v = 0.9;
  c.lin.w = 1.0;
  c.target_twist << 0, 0.9, 0, 0, 0, 0.5;
  CHECK(e.speed_violation(c).empty());
  c.target_twist << 0.8, 0.8, 0, 0, 0, 0.5;  // 1.13 m/s
  CHECK_THAT(e.speed_violation(c), Catch::Contains("TRACK target moving at 1.131"));
  c.target_twist << 0, 0, 0, 0, 0, 2.5;
  CHECK_THAT(e.speed_violation(c), Catch::Contains("turning"));

  Envelope bad = e;
  bad.tcp_min.z() = 2.0;
  CHECK_THROWS_AS(bad.validate(), std::invalid_argument);
  bad = e;
  bad.max_speed_mps = 0;
  CHECK_THROWS_AS(bad.validate(), std::invalid_argument);
  bad = e;
  bad.tcp_max.x() = INFINITY;
  CHECK_THROWS_AS(bad.validate(), std::invalid_argument);
}
