#include <catch2/catch.hpp>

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
  LockstepGate gate(lcm, ch, {{"tracker", "STEP_IN"}}, 0.2);
  LockstepAcker acker(lcm, ch, "tracker", "STEP_IN");
  acker.idle();  // "here"
  REQUIRE(gate.wait_for_peers(1.0, {}));

  msgs::publish(lcm, "STEP_IN", stepping_message(7));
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
  msgs::publish(lcm, "STEP_IN", stepping_message(9));
  gate.expect("STEP_IN", 9);
  CHECK(gate.wait({}));
  CHECK(gate.timeouts() == 1);

  // A malformed answer is counted, not believed.
  const unsigned char junk[30] = {1, 2, 3};
  lcm.publish(ch.lockstep(), junk, sizeof junk);
  pump(lcm);
  CHECK(gate.health().rejected_count() == 1);
}

TEST_CASE("lockstep: a gate without its peers gives up waiting for them", "[runtime]") {
  lcm::LCM lcm("memq://");
  msgs::Channels ch;
  LockstepGate gate(lcm, ch, cell_lockstep_peers(ch), 0.1);
  LockstepAcker tracker(lcm, ch, "tracker", ch.stereo());
  tracker.idle();
  CHECK_FALSE(gate.wait_for_peers(0.2, {}));  // the planner never says it is there
  LockstepAcker planner(lcm, ch, "planner", ch.arm_status());
  planner.idle();
  CHECK(gate.wait_for_peers(0.5, {}));
}
