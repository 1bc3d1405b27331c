#include <catch2/catch.hpp>
#include <cmath>
#include <lcm/lcm-cpp.hpp>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/nodes/tracker_node.hpp"
#include "vgrip/sim/sim_node.hpp"

using namespace vgrip;
using namespace vgrip::sim;

TEST_CASE("simulator and tracker nodes over memq: features of a part on the moving belt match the truth", "[sim]") {
  lcm::LCM lcm("memq://");
  SimNodeConfig sc;
  sc.parts = 1;
  sc.world.belt.speed = 0.1;
  sc.world.belt.centre = Vec3(1.2, 0.0, 0.45);  // the part starts 0.7 m to the side, well within reach
  sc.world.belt.length = 2.0;
  SimNode sim(lcm, sc);
  nodes::TrackerNodeConfig tc;
  tc.rig = StereoRig{sc.rig.c1, sc.rig.c2, sc.rig.X_FC1.inverse() * sc.rig.X_FC2};
  tc.part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0);  // the sim's part 0
  nodes::TrackerNode tracker(lcm, tc);
  nodes::Health h("test");
  nodes::MessageClock clock;
  std::vector<features_t> feats;
  std::vector<sim_truth_t> truth;
  nodes::Inbox<features_t> in_f(lcm, sc.channels.features(), h, clock, [&](const features_t& m) { feats.push_back(m); });
  nodes::Inbox<sim_truth_t> in_t(lcm, sc.channels.sim_truth(), h, clock, [&](const sim_truth_t& m) { truth.push_back(m); });
  auto run = [&](double seconds) {
    for (double t = 0; t < seconds; t += sc.world.dt) {
      sim.step();
      while (lcm.handleTimeout(0) > 0) {
      }
    }
  };
  // Put the cameras 0.45 m above where the part will be, looking down; let the part ride into view.
  run(0.3);
  const Transform X_RW = sim.world().part_pose(0);
  Transform X_RC1 = Transform::Identity();
  X_RC1.linear() = rotation_from_euler_zyx({0.0, 0.0, M_PI});
  X_RC1.translation() = X_RW.translation() + Vec3(0, 0.05, 0.03 + 0.45);
  const ArmModel model(sc.world.geometry, sc.world.limits);
  const IkResult ik = model.inverse(X_RC1 * sc.rig.X_FC1.inverse(), sim.world().joint_positions());
  REQUIRE(ik.ok());
  sim.world().reset_joints(ik.q);  // teleport the arm into place for this test
  ArmCommand hold;
  hold.mode = ArmMode::Ptp;
  hold.joint_target = true;
  hold.q = ik.q;
  msgs::publish(lcm, sc.channels.arm_command(), msgs::to_lcm(hold, sim.utime(), 1));
  feats.clear();
  truth.clear();
  run(1.0);
  REQUIRE(feats.size() >= 28);
  int with_pose = 0;
  double worst_mm = 0;
  for (const features_t& f : feats) {
    CHECK(f.utime % 1000 == 0);  // stamped with the exposure (simulation milliseconds)
    if (!f.has_pose) continue;
    ++with_pose;
    // The truth published with the same exposure.
    for (const sim_truth_t& t : truth)
      if (t.utime == f.utime) {
        const Transform X_RF = msgs::from_lcm(t.X_RF, "X_RF");
        const Transform X_RWt = msgs::from_lcm(t.X_RW[0].data(), "X_RW");
        const Transform X_C1W_true = (X_RF * sc.rig.X_FC1).inverse() * X_RWt;
        const Transform X_C1W = msgs::from_lcm(f.X_C1W, "X_C1W");
        worst_mm = std::max(worst_mm, (X_C1W.translation() - X_C1W_true.translation()).norm() * 1e3);
        CHECK(rotation_distance(X_C1W.linear(), X_C1W_true.linear()) < 0.3 * M_PI / 180);
      }
  }
  INFO("frames with a pose: " << with_pose << " of " << feats.size() << ", worst " << worst_mm << " mm");
  CHECK(with_pose >= 15);  // the part rides 10 cm through the view in this second
  CHECK(worst_mm < 1.0);
  CHECK(tracker.health().rejected_count() == 0);
}
