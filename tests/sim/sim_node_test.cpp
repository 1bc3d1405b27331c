#include <catch2/catch.hpp>
#include <cmath>
#include <lcm/lcm-cpp.hpp>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"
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
  runtime::Health h("test");
  runtime::MessageClock clock;
  std::vector<arm_status_t> status;
  std::vector<std::int64_t> image_utimes;
  int image_w = 0;
  runtime::Inbox<arm_status_t> in_status(lcm, vgrip::msgs::BusAuth::insecure(), ch.arm_status(), h, clock, [&](const arm_status_t& m) { status.push_back(m); });
  runtime::Inbox<stereo_image_t> in_img(lcm, vgrip::msgs::BusAuth::insecure(), ch.stereo(), h, clock, [&](const stereo_image_t& m) {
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
  CHECK(status.size() == 49);        // 250 Hz (the first began the stream: held until the next followed it)
  CHECK(image_utimes.size() == 5);   // 30 Hz (every 33 steps), the first likewise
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
  REQUIRE(msgs::publish(lcm, vgrip::msgs::BusAuth::insecure(), ch.arm_command(), msgs::to_lcm(ptp, sim.utime(), seq++)) == 0);
  run(3.0);
  CHECK(status.back().command_seq == 1);
  const Transform X_RF1 = msgs::from_lcm(status.back().X_RF, "X_RF");
  CHECK(((X_RF1 * cfg.world.X_FG).translation() - ptp.X_RG.translation()).norm() < 1e-4);
  // Out of reach: refused, counted, the arm holds where it is.
  ArmCommand far = ptp;
  far.X_RG.translation() = Vec3(4.0, 0, 1.0);
  msgs::publish(lcm, vgrip::msgs::BusAuth::insecure(), ch.arm_command(), msgs::to_lcm(far, sim.utime(), seq++));
  run(0.5);
  CHECK(sim.health().count(msgs::Reject::Invalid) == 1);
  CHECK_THAT(sim.health().last_error(), Catch::Contains("out of reach"));
  CHECK((msgs::from_lcm(status.back().X_RF, "X_RF").translation() - X_RF1.translation()).norm() < 1e-4);
  // Malformed and replayed commands change nothing and are counted.
  std::vector<uint8_t> junk = msgs::encode(msgs::to_lcm(ptp, sim.utime(), seq));
  junk.resize(junk.size() / 2);
  lcm.publish(ch.arm_command(), junk.data(), static_cast<unsigned>(junk.size()));
  msgs::publish(lcm, vgrip::msgs::BusAuth::insecure(), ch.arm_command(), msgs::to_lcm(ptp, sim.utime(), 1));  // an old seq again
  run(0.1);
  CHECK(sim.health().count(msgs::Reject::Truncated) == 1);
  CHECK(sim.health().count(msgs::Reject::OutOfOrder) == 1);
  // TRACK without fresh commands: the watchdog stops the arm.
  ArmCommand track = ptp;
  track.mode = ArmMode::Track;
  msgs::publish(lcm, vgrip::msgs::BusAuth::insecure(), ch.arm_command(), msgs::to_lcm(track, sim.utime(), seq++));
  run(0.5);
  CHECK(sim.controller().status().mode == ArmMode::Hold);
  CHECK(sim.health().count(msgs::Reject::Stale) == 1);
}

TEST_CASE("signed commands: forged, tampered, unsigned, replayed, reordered and stale ones change nothing", "[sim]") {
  lcm::LCM lcm("memq://");
  REQUIRE(lcm.good());
  const msgs::BusAuth key({msgs::CellKey(std::vector<std::uint8_t>(32, 0x5a))}),
      wrong({msgs::CellKey(std::vector<std::uint8_t>(32, 0xa5))}), plain;
  SimNodeConfig cfg;
  cfg.parts = 0;
  cfg.auth = key;
  cfg.command_guard.window_s = 0.25;
  SimNode sim(lcm, cfg);
  const msgs::Channels& ch = cfg.channels;
  runtime::Health h("test");
  runtime::MessageClock clock;
  arm_status_t last{};
  runtime::Inbox<arm_status_t> in_status(lcm, key, ch.arm_status(), h, clock, [&](const arm_status_t& m) { last = m; });
  auto run = [&](double seconds) {
    for (double t = 0; t < seconds; t += cfg.world.dt) {
      sim.step();
      while (lcm.handleTimeout(0) > 0) {
      }
    }
  };
  const auto tcp = [&]() -> Vec3 { return (msgs::from_lcm(last.X_RF, "X_RF") * cfg.world.X_FG).translation(); };
  run(0.2);
  const Vec3 p0 = tcp();
  const auto ptp_to = [&](const Vec3& d, std::int64_t seq, std::int64_t utime) {
    ArmCommand c;
    c.mode = ArmMode::Ptp;
    c.X_RG = msgs::from_lcm(last.X_RF, "X_RF") * cfg.world.X_FG;
    c.X_RG.translation() = p0 + d;
    return msgs::to_lcm(c, utime, seq);
  };
  const auto send = [&](const arm_command_t& m, const msgs::BusAuth& a) {
    REQUIRE(msgs::publish(lcm, a, ch.arm_command(), m) == 0);
  };
  const auto unmoved = [&] {
    run(0.3);
    CHECK(last.command_seq == -1);
    CHECK((tcp() - p0).norm() < 1e-6);
  };
  const Vec3 a(0, 0.1, -0.1), b(0, -0.1, -0.1), evil(0.3, 0.3, 0.3);

  // A forged tag (another key), a command with a huge seq among them so that it would shut out the rest.
  send(ptp_to(evil, 1000000, sim.utime()), wrong);
  // A valid command altered on the way (its target moved 0.3 m).
  std::vector<std::uint8_t> tampered = key.seal(ch.arm_command(), msgs::encode(ptp_to(a, 3, sim.utime())));
  tampered[8 + 16 + 2 + 3 * 8] ^= 0x40;
  lcm.publish(ch.arm_command(), tampered.data(), static_cast<unsigned>(tampered.size()));
  // Unsigned.
  send(ptp_to(evil, 4, sim.utime()), plain);
  unmoved();
  CHECK(sim.health().count(msgs::Reject::UnknownKey) == 1);
  CHECK(sim.health().count(msgs::Reject::Unauthenticated) == 1);
  CHECK(sim.health().count(msgs::Reject::Unsigned) == 1);
  // Signed but stale (1 s behind the arm's clock) or from the future; a seq ahead of the arm's clock
  // (no planner counts that fast: it would shut out every later command).
  send(ptp_to(evil, 5, sim.utime() - 1000000), key);
  send(ptp_to(evil, 6, sim.utime() + 1000000), key);
  send(ptp_to(evil, sim.utime() + 10000000, sim.utime()), key);
  unmoved();
  CHECK(sim.health().count(msgs::Reject::Stale) == 2);
  CHECK(sim.health().count(msgs::Reject::Invalid) == 1);

  // A valid one moves the arm (neither forged seq raised the bar).
  const arm_command_t good = ptp_to(a, 10, sim.utime());
  send(good, key);
  run(0.05);
  CHECK(last.command_seq == 10);
  // Replayed at once (inside the window: caught by its seq) and an older command after it (reordered).
  send(good, key);
  send(ptp_to(evil, 9, sim.utime()), key);
  run(3.0);
  CHECK(sim.health().count(msgs::Reject::Duplicate) == 1);
  CHECK(sim.health().count(msgs::Reject::OutOfOrder) == 1);
  CHECK(last.command_seq == 10);
  CHECK((tcp() - (p0 + a)).norm() < 1e-4);
  // Replayed much later: outside the window.
  send(good, key);
  run(0.1);
  CHECK(sim.health().count(msgs::Reject::Stale) == 3);
  // A restarted planner: its seq starts at the arm's utime now, a jump forward the arm takes.
  send(ptp_to(b, sim.utime(), sim.utime()), key);
  run(3.0);
  CHECK(last.command_seq > 10);
  CHECK((tcp() - (p0 + b)).norm() < 1e-4);
  // What health_t reports, per input.
  const health_t hm = sim.health().to_lcm(sim.utime(), 0);
  bool listed = false;
  for (int i = 0; i < hm.num_drops; ++i)
    listed = listed || (hm.drop_channel[i] == ch.arm_command() && hm.drop_reason[i] == "unknown_key" && hm.drop_count[i] == 1);
  CHECK(listed);
}

TEST_CASE("the conveyor interlock: an arm stopped by its watchdog with the jaws over the belt stops the belt until they leave",
          "[sim]") {
  lcm::LCM lcm("memq://");
  REQUIRE(lcm.good());
  SimNodeConfig cfg;
  cfg.parts = 1;
  SimNode sim(lcm, cfg);
  const msgs::Channels& ch = cfg.channels;
  const BeltConfig& belt = cfg.world.belt;
  std::int64_t seq = 1;
  const auto run = [&](double seconds) {
    for (double t = 0; t < seconds; t += cfg.world.dt) {
      sim.step();
      while (lcm.handleTimeout(0) > 0) {
      }
    }
  };
  // The jaws pointing down over the belt, h above its top; TRACK there streamed every 4 ms for a while.
  const auto above_belt = [&](double h) {
    return make_transform(rotation_from_euler_zyx({0, 0, M_PI}), belt.centre + Vec3(-0.2, 0.4, h));
  };
  const auto track_for = [&](const Transform& X_RG, double seconds) {
    ArmCommand c;
    c.mode = ArmMode::Track;
    c.X_RG = X_RG;
    c.lin = LinLimits{1.5, 6.0, 2.5, 10.0};  // as the planner tracks
    for (double t = 0; t < seconds; t += 0.004) {
      msgs::publish(lcm, msgs::BusAuth::insecure(), ch.arm_command(), msgs::to_lcm(c, sim.utime(), seq++));
      run(0.004);
    }
  };
  const auto part_speed = [&] { return sim.world().part_velocity(0).dot(belt.direction.normalized()); };
  track_for(above_belt(0.3), 2.5);
  REQUIRE(((sim.world().X_RF() * cfg.world.X_FG).translation() - above_belt(0.3).translation()).norm() < 1e-3);
  // Stopped 30 cm above the belt: out of the parts' way, the belt runs on.
  run(0.5);
  CHECK(sim.controller().status().mode == ArmMode::Hold);
  CHECK(sim.belt_interlock_stops() == 0);
  CHECK(part_speed() == Approx(belt.speed).epsilon(0.02));
  // Stopped 8 cm above it (a part would run into the fingers): the belt stops with the arm.
  track_for(above_belt(0.08), 1.5);
  REQUIRE(((sim.world().X_RF() * cfg.world.X_FG).translation() - above_belt(0.08).translation()).norm() < 1e-3);
  CHECK(part_speed() == Approx(belt.speed).epsilon(0.02));  // running while the arm is commanded
  run(0.5);
  CHECK(sim.belt_interlock_stops() == 1);
  CHECK(sim.belt_interlocked());
  CHECK(std::abs(part_speed()) < 1e-3);
  const Vec3 p_still = sim.world().part_pose(0).translation();
  run(1.0);
  CHECK((sim.world().part_pose(0).translation() - p_still).norm() < 1e-4);
  // Commanded out of the zone: the belt runs again at its speed.
  track_for(above_belt(0.3), 1.5);
  CHECK_FALSE(sim.belt_interlocked());
  CHECK(part_speed() == Approx(belt.speed).epsilon(0.02));
  CHECK(sim.belt_interlock_stops() == 1);
}

TEST_CASE("the simulator node retires parts at rest off the belt: no longer stepped, drawn or in the truth", "[sim]") {
  lcm::LCM lcm("memq://");
  REQUIRE(lcm.good());
  SimNodeConfig cfg;
  cfg.parts = 1;  // on the belt
  SimNode sim(lcm, cfg);
  const int floor_part = sim.add_part(Transform(Eigen::Translation3d(0.9, -0.9, 0.031)));  // put down beside the robot
  std::vector<sim_truth_t> truth;
  runtime::Health h("test");
  runtime::MessageClock clock;
  runtime::Inbox<sim_truth_t> in(lcm, msgs::BusAuth::insecure(), cfg.channels.sim_truth(), h, clock,
                                 [&](const sim_truth_t& m) { truth.push_back(m); });
  for (int k = 0; k < 1500; ++k) {
    sim.step();
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  CHECK(sim.parts_retired() == 1);
  CHECK(sim.world().part_retired(floor_part));
  CHECK_FALSE(sim.world().part_retired(0));  // riding the belt
  REQUIRE_FALSE(truth.empty());
  CHECK(truth.back().num_parts == 1);
  CHECK(truth.back().part_ids == std::vector<std::int32_t>{0});
}
