#include <catch2/catch.hpp>
#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <memory>

#include "vgrip/msgs/convert.hpp"
#include "vgrip/sim/conveyor_demo.hpp"

using namespace vgrip;
using namespace vgrip::sim;

namespace {
#ifdef VGRIP_SANITIZED
constexpr int kParts = 1;  // the sanitizers slow rendering and detection several times: one part each
#else
constexpr int kParts = 3;
#endif

void pump(lcm::LCM& lcm) {
  while (lcm.handleTimeout(0) > 0) {
  }
}
}  // namespace

TEST_CASE("lockstep demo: simulator, tracker and planner grip every part at 0.1 m/s, both loop equations", "[demo]") {
  for (const nodes::GripMethod m : {nodes::GripMethod::Exterior15a, nodes::GripMethod::Relative15b}) {
    ConveyorDemoConfig cfg;
    cfg.belt_speed = 0.1;
    cfg.parts = kParts;
    cfg.spawn_period_s = 6;
    cfg.method = m;
    const ConveyorDemoReport r = run_conveyor_demo(cfg);
    INFO("method " << nodes::to_string(m) << ": " << r.to_json());
    CHECK(r.grasped == kParts);
    CHECK(r.grasp_error_mm.max < 1.0);
    CHECK(r.grasp_error_deg.max < 1.0);
    CHECK(r.refused == 0);
    CHECK(r.watchdog_holds == 0);
    CHECK(r.rejected_messages == 0);
    for (const PartOutcome& o : r.outcomes) CHECK(o.blind_s < 1.5);  // the blind final approach stays short
  }
}

TEST_CASE("lockstep demo is deterministic: the same scenario gives the same grasps", "[demo]") {
  ConveyorDemoConfig cfg;
  cfg.belt_speed = 0.25;
  cfg.parts = 1;
  cfg.seed = 7;
  const ConveyorDemoReport a = run_conveyor_demo(cfg), b = run_conveyor_demo(cfg);
  REQUIRE(a.grasped == 1);
  REQUIRE(b.grasped == 1);
  CHECK(a.outcomes[0].grasp_error_mm == b.outcomes[0].grasp_error_mm);
  CHECK(a.outcomes[0].t_grasp_s == b.outcomes[0].t_grasp_s);
  CHECK(a.sim_time_s == b.sim_time_s);
}

TEST_CASE("the planner holds the arm when the tracker dies mid-approach, and resumes when it returns", "[demo]") {
  ConveyorDemoConfig cfg;
  cfg.belt_speed = 0.03;
  cfg.parts = 1;
  const DemoTeaching teaching = teach_demo_grip(cfg);
  SimNodeConfig sc = demo_cell(cfg);
  sc.spawn_along_m = 0.5;  // the part starts just before Look
  lcm::LCM lcm("memq://");
  SimNode sim(lcm, sc);
  auto tracker = std::make_unique<nodes::TrackerNode>(lcm, demo_tracker_config(sc));
  nodes::PlannerNode planner(lcm, demo_planner_config(cfg, teaching.cell, sc));
  using Phase = nodes::PlannerNode::Phase;
  const auto run_until = [&](double t_max, const std::function<bool()>& stop) {
    while (sim.time() < t_max && !stop()) {
      sim.step();
      pump(lcm);
    }
  };
  run_until(10.0, [&] { return planner.phase() == Phase::Track; });
  REQUIRE(planner.phase() == Phase::Track);
  run_until(sim.time() + 0.3, [] { return false; });
  REQUIRE(planner.phase() == Phase::Track);
  tracker.reset();  // the tracker process dies
  const double t_kill = sim.time();
  run_until(t_kill + 1.0, [&] { return planner.phase() == Phase::Hold; });
  REQUIRE(planner.phase() == Phase::Hold);
  CHECK(sim.time() - t_kill < 0.25);  // the watchdog's 150 ms plus a camera period
  CHECK(planner.watchdog_holds() == 1);
  run_until(sim.time() + 0.6, [] { return false; });
  CHECK(sim.controller().status().mode == ArmMode::Hold);  // stopped within its limits, at rest
  const Transform X0 = sim.world().X_RF();
  run_until(sim.time() + 0.3, [] { return false; });
  CHECK((sim.world().X_RF().translation() - X0.translation()).norm() < 1e-4);  // and staying there
  CHECK(planner.phase() == Phase::Hold);
  tracker = std::make_unique<nodes::TrackerNode>(lcm, demo_tracker_config(sc));  // it comes back
  run_until(sim.time() + 1.0, [&] { return planner.phase() == Phase::Track; });
  CHECK(planner.phase() == Phase::Track);
  run_until(sim.time() + 8.0, [&] { return planner.phase() == Phase::Lift; });
  REQUIRE(planner.grasps().size() == 1);
  CHECK(planner.grasps()[0].held);
  CHECK(sim.world().held_part() == 0);
}

TEST_CASE("the planner refuses a grip target out of the arm's reach and never sends it", "[demo]") {
  ConveyorDemoConfig cfg;
  cfg.belt_speed = 0.05;
  cfg.parts = 1;
  DemoTeaching teaching = teach_demo_grip(cfg);
  teaching.cell.X_RGb.translation().x() += 2.0;  // a before-grip pose 2 m further out: beyond the 2.4 m reach
  teaching.cell.X_RGa.translation().x() += 2.0;
  SimNodeConfig sc = demo_cell(cfg);
  sc.spawn_along_m = 0.5;
  lcm::LCM lcm("memq://");
  SimNode sim(lcm, sc);
  nodes::TrackerNode tracker(lcm, demo_tracker_config(sc));
  nodes::PlannerNode planner(lcm, demo_planner_config(cfg, teaching.cell, sc));
  bool ever_tracked = false;
  while (sim.time() < 4.0) {
    sim.step();
    pump(lcm);
    ever_tracked = ever_tracked || sim.controller().status().mode == ArmMode::Track;
  }
  CHECK(planner.refused() >= 1);
  CHECK_THAT(planner.last_message(), Catch::Contains("refused") || Catch::Contains("Look"));
  CHECK_FALSE(ever_tracked);
  CHECK(sim.health().rejected_count() == 0);  // nothing unreachable reached the arm
}

TEST_CASE("the planner refuses to follow a part faster than its TRACK limit", "[demo]") {
  ConveyorDemoConfig cfg;
  cfg.belt_speed = 0.25;
  cfg.parts = 1;
  const DemoTeaching teaching = teach_demo_grip(cfg);
  SimNodeConfig sc = demo_cell(cfg);
  sc.spawn_along_m = 0.5;
  lcm::LCM lcm("memq://");
  SimNode sim(lcm, sc);
  nodes::TrackerNode tracker(lcm, demo_tracker_config(sc));
  nodes::PlannerNodeConfig pc = demo_planner_config(cfg, teaching.cell, sc);
  pc.track.v = 0.2;  // the belt runs at 0.25 m/s
  nodes::PlannerNode planner(lcm, pc);
  while (sim.time() < 3.0 && planner.refused() == 0) {
    sim.step();
    pump(lcm);
  }
  CHECK(planner.refused() >= 1);
  CHECK_THAT(planner.last_message(), Catch::Contains("beyond 90 % of the TRACK limit"));
  CHECK(planner.grasps().empty());
}
