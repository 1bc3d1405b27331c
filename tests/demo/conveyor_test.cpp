#include <catch2/catch.hpp>

#include <string>
#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <functional>
#include <limits>
#include <memory>

#include "vgrip/msgs/convert.hpp"
#include "vgrip/demo/conveyor_demo.hpp"

using namespace vgrip;
using namespace vgrip::sim;
using namespace vgrip::demo;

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

/// One part of the demo cell fed just before Look, and its three nodes over memq. Tests change the taught
/// cell or the planner's config, then start the nodes.
struct Cell {
  ConveyorDemoConfig cfg;
  DemoTeaching teaching;
  SimNodeConfig sc;
  lcm::LCM lcm{"memq://"};
  std::unique_ptr<SimNode> sim;
  std::unique_ptr<nodes::TrackerNode> tracker;
  std::unique_ptr<nodes::PlannerNode> planner;

  explicit Cell(double belt_speed) {
    cfg.belt_speed = belt_speed;
    cfg.parts = 1;
    teaching = teach_demo_grip(cfg);
    sc = demo_cell(cfg);
    sc.spawn_along_m = 0.5;  // the part starts just before Look
  }
  nodes::PlannerNodeConfig planner_config() const { return demo_planner_config(cfg, teaching.cell, sc); }
  void start(const nodes::PlannerNodeConfig& pc) {
    sim = std::make_unique<SimNode>(lcm, sc);
    tracker = std::make_unique<nodes::TrackerNode>(lcm, demo_tracker_config(sc));
    planner = std::make_unique<nodes::PlannerNode>(lcm, pc);
  }
  /// Steps the cell, every message handled after each step, until t_max or until `stop` says so.
  void run_until(double t_max, const std::function<bool()>& stop = [] { return false; }) {
    while (sim->time() < t_max && !stop()) {
      sim->step();
      pump(lcm);
    }
  }
};
}  // namespace

TEST_CASE("lockstep demo: simulator, tracker and planner grip every part at 0.1 m/s, both loop equations", "[demo][scenario]") {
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

TEST_CASE("lockstep demo: identical parts 0.15 m apart at 0.25 m/s: each part gone for is gripped, and the jaws close on "
          "no other, both loop equations",
          "[demo][scenario]") {
  for (const nodes::GripMethod m : {nodes::GripMethod::Exterior15a, nodes::GripMethod::Relative15b}) {
    ConveyorDemoConfig cfg;
    cfg.belt_speed = 0.25;
    cfg.spawn_period_s = 0.6;  // 0.15 m: two or three parts in the cameras' view at Look
    cfg.parts = 60;
    cfg.attempts = 3;
    cfg.seed = 57;
    cfg.method = m;
    const ConveyorDemoReport r = run_conveyor_demo(cfg);
    INFO("method " << nodes::to_string(m) << ": " << r.to_json());
    CHECK(r.attempted == 3);
    CHECK(r.attempts_missed == 0);
    CHECK(r.grasped == 3);
    CHECK(r.passed > 10);            // most parts pass: one arm's cycle is about 5 s
    CHECK(r.wrong_instance == 0);    // the simulator's truth: the jaws held the part tracking began on
    CHECK(r.target_switches == 0);   // and the prediction never came nearer another
    CHECK(r.collision_samples == 0); // the jaws clear the neighbours, coming in and lifting
    CHECK(r.grasp_error_mm.max < 1.0);
    CHECK(r.rejected_messages == 0);
  }
}

TEST_CASE("lockstep demo: parts closer than 0.15 m on the belt are refused before anything runs, with the period that would do",
          "[demo][scenario]") {
  ConveyorDemoConfig cfg;
  cfg.belt_speed = 0.5;
  cfg.spawn_period_s = 0.25;  // 0.125 m
  try {
    run_conveyor_demo(cfg);
    FAIL("a denser stream than the cell is laid out for ran");
  } catch (const std::invalid_argument& e) {
    CHECK_THAT(e.what(), Catch::Contains("0.125") && Catch::Contains("--period 0.3"));
  }
  cfg.spawn_period_s = 0.3;
  CHECK(cfg.stream());
}

TEST_CASE("lockstep demo: a belt 30 % faster at each blind approach is gripped with the conveyor's encoder (its counter "
          "near the top of int64) and missed without it",
          "[demo][scenario]") {
  ConveyorDemoConfig cfg;
  cfg.belt_speed = 0.5;
  cfg.parts = kParts;
  cfg.seed = 43;
  cfg.belt_step_at_grip = 1.3;
  cfg.encoder_start_counts = std::numeric_limits<std::int64_t>::max() - 100000000;  // 5 km of belt before the top
  const ConveyorDemoReport with = run_conveyor_demo(cfg);
  INFO("with the encoder: " << with.to_json());
  CHECK(with.grasped == kParts);
  CHECK(with.grasp_error_mm.max < 4.0);  // the part slips on the belt as it speeds up: vision cannot see that blind
  CHECK(with.rejected_messages == 0);
  cfg.encoder = false;
  const ConveyorDemoReport without = run_conveyor_demo(cfg);
  INFO("without: " << without.to_json());
  CHECK(without.grasped < kParts);
}

TEST_CASE("lockstep demo: a 1 m/s belt, cameras at 60 Hz and the cell laid out upstream: every part gripped, both loop "
          "equations",
          "[demo][scenario]") {
  for (const nodes::GripMethod m : {nodes::GripMethod::Exterior15a, nodes::GripMethod::Relative15b}) {
    ConveyorDemoConfig cfg;
    cfg.belt_speed = 1.0;
    cfg.camera_hz = 60;
    cfg.parts = kParts;
    cfg.seed = 31;
    cfg.method = m;
    const ConveyorDemoReport r = run_conveyor_demo(cfg);
    INFO("method " << nodes::to_string(m) << ": " << r.to_json());
    CHECK(r.grasped == kParts);
    CHECK(r.grasp_error_mm.max < 2.0);
    CHECK(r.grasp_error_deg.max < 1.0);
    CHECK(r.refused == 0);
  }
}

TEST_CASE("lockstep demo is deterministic: the same scenario gives the same grasps", "[demo][scenario]") {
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

TEST_CASE("the planner holds the arm when the tracker dies mid-approach, and resumes when it returns", "[demo][scenario]") {
  Cell c(0.03);
  c.start(c.planner_config());
  SimNode& sim = *c.sim;
  nodes::PlannerNode& planner = *c.planner;
  using Phase = nodes::PlannerNode::Phase;
  c.run_until(10.0, [&] { return planner.phase() == Phase::Track; });
  REQUIRE(planner.phase() == Phase::Track);
  c.run_until(sim.time() + 0.3);
  REQUIRE(planner.phase() == Phase::Track);
  c.tracker.reset();  // the tracker process dies
  const double t_kill = sim.time();
  c.run_until(t_kill + 1.0, [&] { return planner.phase() == Phase::Hold; });
  REQUIRE(planner.phase() == Phase::Hold);
  CHECK(sim.time() - t_kill < 0.25);  // the watchdog's 150 ms plus a camera period
  CHECK(planner.watchdog_holds() == 1);
  c.run_until(sim.time() + 0.6);
  CHECK(sim.controller().status().mode == ArmMode::Hold);  // stopped within its limits, at rest
  const Transform X0 = sim.world().X_RF();
  c.run_until(sim.time() + 0.3);
  CHECK((sim.world().X_RF().translation() - X0.translation()).norm() < 1e-4);  // and staying there
  CHECK(planner.phase() == Phase::Hold);
  c.tracker = std::make_unique<nodes::TrackerNode>(c.lcm, demo_tracker_config(c.sc));  // it comes back
  c.run_until(sim.time() + 1.0, [&] { return planner.phase() == Phase::Track; });
  CHECK(planner.phase() == Phase::Track);
  c.run_until(sim.time() + 8.0, [&] { return planner.phase() == Phase::Lift; });
  REQUIRE(planner.grasps().size() == 1);
  CHECK(planner.grasps()[0].held);
  CHECK(sim.world().held_part() == 0);
}

TEST_CASE("the planner refuses a grip target out of the arm's reach and never sends it", "[demo][scenario]") {
  Cell c(0.05);
  c.teaching.cell.X_RGb.translation().x() += 2.0;  // a before-grip pose 2 m further out: beyond the 2.4 m reach
  c.teaching.cell.X_RGa.translation().x() += 2.0;
  c.start(c.planner_config());
  bool ever_tracked = false;
  std::string refusal;  // the planner's message when it gave the part up (it says "at Look" again later)
  c.run_until(4.0, [&] {
    ever_tracked = ever_tracked || c.sim->controller().status().mode == ArmMode::Track;
    if (refusal.empty() && c.planner->last_message().rfind("target refused: ", 0) == 0) refusal = c.planner->last_message();
    return false;
  });
  CHECK(c.planner->refused() >= 1);
  CHECK_THAT(refusal, Catch::StartsWith("target refused: out of reach"));
  CHECK_FALSE(ever_tracked);
  CHECK(c.sim->health().rejected_count() == 0);  // nothing unreachable reached the arm
}

TEST_CASE("the planner refuses to follow a part faster than its TRACK limit", "[demo][scenario]") {
  Cell c(0.25);
  nodes::PlannerNodeConfig pc = c.planner_config();
  pc.track.v = 0.2;  // the belt runs at 0.25 m/s
  c.start(pc);
  c.run_until(3.0, [&] { return c.planner->refused() > 0; });
  CHECK(c.planner->refused() >= 1);
  CHECK_THAT(c.planner->last_message(), Catch::Contains("beyond 90 % of the TRACK limit"));
  CHECK(c.planner->grasps().empty());
}
