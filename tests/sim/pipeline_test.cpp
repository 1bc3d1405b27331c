#include <catch2/catch.hpp>
#include <cmath>
#include <lcm/lcm-cpp.hpp>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"
#include "vgrip/nodes/tracker_node.hpp"
#include "vgrip/sim/sim_node.hpp"

using namespace vgrip;
using namespace vgrip::sim;

TEST_CASE("simulator and tracker nodes over memq: features of a part on the moving belt match the truth", "[sim][scenario]") {
  lcm::LCM lcm("memq://");
  SimNodeConfig sc;
  sc.parts = 1;
  sc.world.belt.speed = 0.1;
  sc.world.belt.centre = Vec3(1.2, 0.0, 0.45);  // the part starts 0.7 m to the side, well within reach
  sc.world.belt.length = 2.0;
  SimNode sim(lcm, sc);
  nodes::TrackerNodeConfig tc;
  tc.rig = StereoRig{sc.rig.c1, sc.rig.c2, sc.rig.X_FC1.inverse() * sc.rig.X_FC2};
  tc.part = BoxPartModel::with_tags(kCellPartSize, 0);  // the sim's part 0
  nodes::TrackerNode tracker(lcm, tc);
  runtime::Health h("test");
  runtime::MessageClock clock;
  std::vector<features_t> feats;
  std::vector<sim_truth_t> truth;
  runtime::Inbox<features_t> in_f(lcm, vgrip::msgs::BusAuth::insecure(), sc.channels.features(), h, clock, [&](const features_t& m) { feats.push_back(m); });
  runtime::Inbox<sim_truth_t> in_t(lcm, vgrip::msgs::BusAuth::insecure(), sc.channels.sim_truth(), h, clock, [&](const sim_truth_t& m) { truth.push_back(m); });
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
  msgs::publish(lcm, vgrip::msgs::BusAuth::insecure(), sc.channels.arm_command(), msgs::to_lcm(hold, sim.utime(), 1));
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

TEST_CASE("parts held tilted in a rack: still where their fixtures hold them, their tilt measured by the tracker", "[sim][scenario]") {
  lcm::LCM lcm("memq://");
  SimNodeConfig sc;
  sc.parts = 3;
  sc.placement = Placement::Rack;
  sc.station = Vec3(1.3, -0.2, 0.6);
  sc.part_spacing = 0.2;
  sc.deviation_m = 0.005;
  sc.deviation_rad = 8 * M_PI / 180;
  sc.spawn_yaw_rad = 0.3;
  sc.seed = 4;
  SimNode sim(lcm, sc);
  REQUIRE(sim.world().part_count() == 3);
  std::vector<Transform> placed;
  double most_tilt = 0;
  for (int i = 0; i < 3; ++i) {
    placed.push_back(sim.world().part_pose(i));
    const Vec3 nominal = sc.station + Vec3(0, i * sc.part_spacing, 0);
    CHECK((placed[i].translation() - nominal).cwiseAbs().maxCoeff() <= sc.deviation_m + 1e-12);
    const double tilt = std::acos(std::clamp(placed[i].linear()(2, 2), -1.0, 1.0));
    CHECK(tilt <= std::sqrt(2.0) * sc.deviation_rad + 1e-9);
    most_tilt = std::max(most_tilt, tilt);
  }
  CHECK(most_tilt > 2 * M_PI / 180);  // the deviations are there
  nodes::TrackerNodeConfig tc;
  tc.rig = StereoRig{sc.rig.c1, sc.rig.c2, sc.rig.X_FC1.inverse() * sc.rig.X_FC2};
  tc.part = BoxPartModel::with_tags(kCellPartSize, 6);  // the sim's part 1 (tags 6..11)
  nodes::TrackerNode tracker(lcm, tc);
  runtime::Health h("test");
  runtime::MessageClock clock;
  std::vector<features_t> feats;
  runtime::Inbox<features_t> in_f(lcm, vgrip::msgs::BusAuth::insecure(), sc.channels.features(), h, clock, [&](const features_t& m) { feats.push_back(m); });
  // The middle part where the cameras' axes meet, 0.45 m below camera 1, looking down.
  Transform X_RC1 = Transform::Identity();
  X_RC1.linear() = rotation_from_euler_zyx({0.0, 0.0, M_PI});
  X_RC1.translation() = placed[1].translation() + Vec3(0, 0, 0.03 + 0.45);
  const ArmModel model(sc.world.geometry, sc.world.limits);
  const IkResult ik = model.inverse(X_RC1 * sc.rig.X_FC1.inverse(), sim.world().joint_positions());
  REQUIRE(ik.ok());
  sim.world().reset_joints(ik.q);
  ArmCommand hold;
  hold.mode = ArmMode::Ptp;
  hold.joint_target = true;
  hold.q = ik.q;
  msgs::publish(lcm, vgrip::msgs::BusAuth::insecure(), sc.channels.arm_command(), msgs::to_lcm(hold, sim.utime(), 1));
  for (double t = 0; t < 0.7; t += sc.world.dt) {
    sim.step();
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  for (int i = 0; i < 3; ++i) CHECK(sim.world().part_pose(i).isApprox(placed[i], 1e-12));
  int with_pose = 0;
  for (const features_t& f : feats) {
    if (!f.has_pose) continue;
    ++with_pose;
    const Transform X_RW = msgs::from_lcm(f.X_RF, "X_RF") * sc.rig.X_FC1 * msgs::from_lcm(f.X_C1W, "X_C1W");
    CHECK((X_RW.translation() - placed[1].translation()).norm() < 1e-3);
    CHECK(rotation_distance(X_RW.linear(), placed[1].linear()) < 0.3 * M_PI / 180);
  }
  CHECK(with_pose >= 15);
}
