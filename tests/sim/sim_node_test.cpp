#include <catch2/catch.hpp>
#include <cmath>
#include <lcm/lcm-cpp.hpp>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/sim/sim_node.hpp"

using namespace vgrip;
using namespace vgrip::sim;

TEST_CASE("the simulator node over memq: status, images, commands, refusals and malformed input", "[sim]") {
  lcm::LCM lcm("memq://");
  REQUIRE(lcm.good());
  SimNodeConfig cfg;
  cfg.parts = 2;
  SimNode sim(lcm, cfg);
  const msgs::Channels& ch = cfg.channels;
  // A listener like the planner and tracker, through the same guarded inboxes.
  nodes::Health h("test");
  nodes::MessageClock clock;
  std::vector<arm_status_t> status;
  std::vector<std::int64_t> image_utimes;
  int image_w = 0;
  nodes::Inbox<arm_status_t> in_status(lcm, ch.arm_status(), h, clock, [&](const arm_status_t& m) { status.push_back(m); });
  nodes::Inbox<stereo_image_t> in_img(lcm, ch.stereo(), h, clock, [&](const stereo_image_t& m) {
    image_utimes.push_back(m.utime);
    image_w = m.c1.width;
  });
  auto run = [&](double seconds) {
    for (double t = 0; t < seconds; t += cfg.world.dt) {
      sim.step();
      while (lcm.handleTimeout(0) > 0) {
      }
    }
  };
  run(0.2);
  CHECK(status.size() == 50);        // 250 Hz
  CHECK(image_utimes.size() == 6);   // 30 Hz (every 33 steps)
  CHECK(image_w == 640);
  CHECK(status.back().utime == 200000);
  CHECK(h.rejected_count() == 0);
  // A PTP command moves the arm; arm_status reports the command seq and the motion.
  const Transform X_RF0 = msgs::from_lcm(status.back().X_RF, "X_RF");
  ArmCommand ptp;
  ptp.mode = ArmMode::Ptp;
  ptp.X_RG = X_RF0 * cfg.world.X_FG;
  ptp.X_RG.translation() += Vec3(0, 0.2, -0.2);
  int64_t seq = 1;
  REQUIRE(msgs::publish(lcm, ch.arm_command(), msgs::to_lcm(ptp, sim.utime(), seq++)) == 0);
  run(3.0);
  CHECK(status.back().command_seq == 1);
  const Transform X_RF1 = msgs::from_lcm(status.back().X_RF, "X_RF");
  CHECK(((X_RF1 * cfg.world.X_FG).translation() - ptp.X_RG.translation()).norm() < 1e-4);
  // Out of reach: refused, counted, the arm holds where it is.
  ArmCommand far = ptp;
  far.X_RG.translation() = Vec3(4.0, 0, 1.0);
  msgs::publish(lcm, ch.arm_command(), msgs::to_lcm(far, sim.utime(), seq++));
  run(0.5);
  CHECK(sim.health().count(msgs::Reject::Invalid) == 1);
  CHECK_THAT(sim.health().last_error(), Catch::Contains("out of reach"));
  CHECK((msgs::from_lcm(status.back().X_RF, "X_RF").translation() - X_RF1.translation()).norm() < 1e-4);
  // Malformed and replayed commands change nothing and are counted.
  std::vector<uint8_t> junk = msgs::encode(msgs::to_lcm(ptp, sim.utime(), seq));
  junk.resize(junk.size() / 2);
  lcm.publish(ch.arm_command(), junk.data(), static_cast<unsigned>(junk.size()));
  msgs::publish(lcm, ch.arm_command(), msgs::to_lcm(ptp, sim.utime(), 1));  // an old seq again
  run(0.1);
  CHECK(sim.health().count(msgs::Reject::Truncated) == 1);
  CHECK(sim.health().count(msgs::Reject::OutOfOrder) == 1);
  // TRACK without fresh commands: the watchdog stops the arm.
  ArmCommand track = ptp;
  track.mode = ArmMode::Track;
  msgs::publish(lcm, ch.arm_command(), msgs::to_lcm(track, sim.utime(), seq++));
  run(0.5);
  CHECK(sim.controller().status().mode == ArmMode::Hold);
  CHECK(sim.health().count(msgs::Reject::Stale) == 1);
}
