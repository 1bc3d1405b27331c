#include <catch2/catch.hpp>

#include "../support/sample_messages.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/lockstep.hpp"

using namespace vgrip;
using namespace vgrip::runtime;

namespace {
health_t stepping_message(std::int64_t seq) {
  health_t h{};
  h.utime = 1000 * seq;
  h.seq = seq;
  h.node = "sim";
  return h;
}
void pump(lcm::LCM& lcm) {
  while (lcm.handleTimeout(0) > 0) {
  }
}
}  // namespace

TEST_CASE("lockstep: the gate waits for the answers of its peers, and goes on without a silent one", "[runtime]") {
  lcm::LCM lcm("memq://");
  msgs::Channels ch;
  const msgs::BusAuth auth({msgs::CellKey::random()});
  LockstepGate gate(lcm, auth, ch, {{"tracker", "STEP_IN"}}, 0.2);
  LockstepAcker acker(lcm, auth, ch, "tracker", "STEP_IN");
  acker.idle();  // "here"
  REQUIRE(gate.wait_for_peers(1.0, {}));

  msgs::publish(lcm, auth, "STEP_IN", stepping_message(7));
  gate.expect("STEP_IN", 7);
  CHECK(gate.wait({}));
  CHECK(acker.answered() == 1);
  CHECK(gate.timeouts() == 0);

  // Another channel's messages are nobody's business here: nothing to wait for.
  gate.expect("OTHER", 3);
  CHECK(gate.wait({}));

  // Seq 8 never published: the answer cannot come; after the timeout the gate says so and goes on.
  gate.expect("STEP_IN", 8);
  CHECK_FALSE(gate.wait({}));
  CHECK(gate.timeouts() == 1);
  // ... and lockstep resumes with the next answer.
  msgs::publish(lcm, auth, "STEP_IN", stepping_message(9));
  gate.expect("STEP_IN", 9);
  CHECK(gate.wait({}));
  CHECK(gate.timeouts() == 1);

  // A forged step (unsigned, seq far ahead) is not answered, and a forged answer is not believed: the
  // gate still waits for the real one.
  msgs::publish(lcm, msgs::BusAuth::insecure(), "STEP_IN", stepping_message(1000000));
  step_ack_t forged = samples::step_ack();
  forged.channel = "STEP_IN";
  forged.acked_seq = 1000000;
  msgs::publish(lcm, msgs::BusAuth::insecure(), ch.lockstep(), forged);
  pump(lcm);
  CHECK(acker.answered() == 2);
  CHECK(gate.health().count(msgs::Reject::Unsigned) == 1);
  gate.expect("STEP_IN", 10);
  CHECK_FALSE(gate.wait({}));
  CHECK(gate.timeouts() == 2);

  // A malformed answer is counted, not believed.
  const unsigned char junk[30] = {1, 2, 3};
  lcm.publish(ch.lockstep(), junk, sizeof junk);
  pump(lcm);
  CHECK(gate.health().rejected_count() == 2);
}

TEST_CASE("lockstep: a gate without its peers gives up waiting for them", "[runtime]") {
  lcm::LCM lcm("memq://");
  msgs::Channels ch;
  const msgs::BusAuth auth;
  LockstepGate gate(lcm, auth, ch, cell_lockstep_peers(ch), 0.1);
  LockstepAcker tracker(lcm, auth, ch, "tracker", ch.stereo());
  tracker.idle();
  CHECK_FALSE(gate.wait_for_peers(0.2, {}));  // the planner never says it is there
  LockstepAcker planner(lcm, auth, ch, "planner", ch.arm_status());
  planner.idle();
  CHECK(gate.wait_for_peers(0.5, {}));
}
