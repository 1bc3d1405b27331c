#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <sstream>

#include "vgrip/sim/scenario.hpp"
#include "vgrip/sim/sim_node.hpp"

using namespace vgrip;
using namespace vgrip::sim;

TEST_CASE("belt profile: parsed from T:V points, linear in between, refused when malformed", "[sim]") {
  const BeltProfile p = BeltProfile::parse({"1:0.2", "2:0.4", "4:-0.1"});
  REQUIRE(p.points.size() == 3);
  CHECK(p.speed_at(0.5, 0.05) == 0.05);  // before the first point: the configured speed
  CHECK(p.speed_at(1.0, 0.05) == Approx(0.2));
  CHECK(p.speed_at(1.5, 0.05) == Approx(0.3));
  CHECK(p.speed_at(3.0, 0.05) == Approx(0.15));
  CHECK(p.speed_at(9.0, 0.05) == Approx(-0.1));
  CHECK(BeltProfile::parse({}).empty());
  for (const char* bad : {"1", "1:", ":0.2", "a:0.2", "1:0.2x", "nan:0.1", "1:inf", "-1:0.1", "1:3"})
    CHECK_THROWS_AS(BeltProfile::parse({bad}), std::invalid_argument);
  CHECK_THROWS_WITH(BeltProfile::parse({"2:0.1", "1:0.2"}), Catch::Contains("times must increase"));
}

TEST_CASE("belt events: seeded steps within +-30 % and stops that restart, ramped, apart, and parse() reads them back", "[sim]") {
  const BeltProfile p = BeltProfile::random_events(12, 0.5, 200, 9);
  REQUIRE(p.points.size() >= 24);  // two points a change, two changes a stop
  CHECK(p.to_string() == BeltProfile::random_events(12, 0.5, 200, 9).to_string());
  CHECK(p.to_string() != BeltProfile::random_events(12, 0.5, 200, 10).to_string());
  int stops = 0, steps = 0;
  for (std::size_t i = 1; i < p.points.size(); ++i) {
    CHECK(p.points[i].t_s > p.points[i - 1].t_s);
    const double v = p.points[i].speed_mps;
    CHECK((v == 0.0 || v == 0.5 || (v >= 0.35 - 1e-12 && v <= 0.65 + 1e-12)));
    if (i % 2 == 1) {  // the end of a ramp of 0.2 s
      CHECK(p.points[i].t_s - p.points[i - 1].t_s == Approx(0.2));
      stops += v == 0.0;
      steps += v != 0.0 && v != 0.5;
    } else {
      CHECK(p.points[i].t_s - p.points[i - 1].t_s >= 0.5 - 1e-9);  // the next change no sooner than 0.5 s after
    }
  }
  CHECK(stops + steps == 12);
  CHECK(stops >= 1);
  CHECK(p.points.front().t_s >= 1.0);
  std::vector<std::string> items;
  std::istringstream in(p.to_string());
  for (std::string x; in >> x;) items.push_back(x);
  const BeltProfile back = BeltProfile::parse(items);
  REQUIRE(back.points.size() == p.points.size());
  CHECK(back.speed_at(100, 0.5) == Approx(p.speed_at(100, 0.5)).margin(1e-3));
  CHECK(BeltProfile::random_events(0, 0.5, 10, 1).empty());
  CHECK_THROWS_AS(BeltProfile::random_events(5, 0.5, 10, 1), std::invalid_argument);
  CHECK_THROWS_AS(BeltProfile::random_events(-1, 0.5, 100, 1), std::invalid_argument);
}

TEST_CASE("the simulator node runs the belt on its profile and a part rides at that speed", "[sim][scenario]") {
  lcm::LCM lcm("memq://");
  REQUIRE(lcm.good());
  SimNodeConfig cfg;
  cfg.parts = 1;
  cfg.world.belt.speed = 0.1;
  cfg.belt_profile = BeltProfile::parse({"1:0.1", "1.5:0.4"});
  SimNode sim(lcm, cfg);
  const Vec3 d = cfg.world.belt.direction.normalized();
  const auto run_to = [&](double t) {
    while (sim.time() < t - 1e-9) sim.step();
  };
  run_to(0.9);
  CHECK(sim.world().belt_speed() == Approx(0.1));
  CHECK(sim.world().part_velocity(0).dot(d) == Approx(0.1).epsilon(0.01));
  run_to(1.25);
  CHECK(sim.world().belt_speed() == Approx(0.25).margin(1e-3));
  run_to(3.0);
  CHECK(sim.world().belt_speed() == Approx(0.4));
  CHECK(sim.world().part_velocity(0).dot(d) == Approx(0.4).epsilon(0.01));
}

TEST_CASE("the truth log writes the flange and every part per sample", "[sim]") {
  WorldConfig wc;
  World w(wc);
  w.add_part(PartSpec{}, Transform(Eigen::Translation3d(wc.belt.centre + Vec3(0, 0, 0.031))));
  const std::string path = (std::filesystem::temp_directory_path() / "vgrip_truth_test.csv").string();
  {
    TruthLog log(path);
    log.write(w, w.gripper_contacts());
    w.step();
    log.write(w, w.gripper_contacts());
  }
  std::ifstream f(path);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(f, line)) lines.push_back(line);
  REQUIRE(lines.size() == 5);
  CHECK(lines[0] == "t_s,body,x_m,y_m,z_m,qw,qx,qy,qz,held,touches,depth_m");
  CHECK(lines[1].rfind("0,flange,", 0) == 0);
  CHECK(lines[4].rfind("0.001,part0,", 0) == 0);
  CHECK(lines[3].substr(lines[3].size() - 3) == ",,0");  // the gripper, high above the belt, touches nothing
  std::filesystem::remove(path);
  CHECK_THROWS_AS(TruthLog("/nonexistent-dir/truth.csv"), std::runtime_error);
}
