#include <catch2/catch.hpp>
#include <lcm/lcm-cpp.hpp>

#include "vgrip/msgs/channels.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"

using namespace vgrip;
using namespace vgrip::msgs;
using namespace vgrip::runtime;

namespace {

arm_status_t status(std::int64_t seq, std::int64_t utime) {
  arm_status_t a{};
  a.utime = utime;
  a.seq = seq;
  for (int i = 0; i < 16; ++i) a.X_RF[i] = (i % 5 == 0) ? 1.0 : 0.0;
  a.mode = arm_command_t::MODE_HOLD;
  a.command_seq = -1;
  return a;
}

void put_i32(std::vector<uint8_t>& b, std::size_t at, int32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(static_cast<uint32_t>(v) >> (24 - 8 * i));
}

}  // namespace

TEST_CASE("a guarded inbox over memq delivers good messages and counts every bad one", "[runtime]") {
  lcm::LCM lcm("memq://");
  REQUIRE(lcm.good());
  const Channels ch{"TEST_"};
  Health health("test-node");
  MessageClock clock;
  std::vector<std::int64_t> got;
  InboxConfig cfg;
  cfg.max_age_us = 100000;
  cfg.accept_restarts = true;
  Inbox<arm_status_t> inbox(lcm, ch.arm_status(), health, clock, [&](const arm_status_t& m) {
    if (m.seq == 6) throw std::runtime_error("handler failed on purpose");
    got.push_back(m.seq);
  }, cfg);
  auto pump = [&] {
    while (lcm.handleTimeout(0) > 0) {
    }
  };
  auto send = [&](const arm_status_t& m) { REQUIRE(publish(lcm, ch.arm_status(), m) == 0); };
  auto send_raw = [&](const std::vector<uint8_t>& b) { lcm.publish(ch.arm_status(), b.data(), static_cast<unsigned>(b.size())); };

  send(status(1, 1000000));
  send(status(2, 1010000));
  pump();
  CHECK(got == std::vector<std::int64_t>{1, 2});

  std::vector<uint8_t> good = encode(status(3, 1020000));
  send_raw({good.begin(), good.begin() + 20});  // truncated
  std::vector<uint8_t> fp = good;
  fp[0] ^= 1;
  send_raw(fp);  // another type's fingerprint
  features_t f{};
  f.num_features = 0;
  f.quality = 0;
  std::vector<uint8_t> wrong_type = encode(f);
  send_raw(wrong_type);
  arm_status_t nan = status(3, 1020000);
  nan.q[0] = NAN;
  send(nan);
  send(status(2, 1010000));    // duplicate
  send(status(1, 1000000));    // out of order
  pump();
  clock.observe(1300000);      // another input of the node moved its message clock on
  send(status(3, 1150000));    // in order on this channel, but 150 ms behind the clock: stale
  pump();
  CHECK(got == std::vector<std::int64_t>{1, 2});
  CHECK(health.count(Reject::Truncated) == 1);
  CHECK(health.count(Reject::Fingerprint) == 2);
  CHECK(health.count(Reject::NotFinite) == 1);
  CHECK(health.count(Reject::Duplicate) == 1);
  CHECK(health.count(Reject::OutOfOrder) == 1);
  CHECK(health.count(Reject::Stale) == 1);

  // The node keeps running: the next good message goes through, a throwing handler is counted.
  send(status(5, 1310000));
  send(status(6, 1320000));
  send(status(7, 1330000));
  pump();
  CHECK(got == std::vector<std::int64_t>{1, 2, 5, 7});
  CHECK(health.count(Reject::Handler) == 1);
  CHECK_THAT(health.last_error(), Catch::Contains("on purpose"));
  CHECK(health.received_count() == 12);
  CHECK(health.rejected_count() == 8);

  // A sender that restarted begins its seq again with newer data: taken, and counted as a restart.
  send(status(0, 1340000));
  send(status(1, 1350000));
  pump();
  CHECK(got == std::vector<std::int64_t>{1, 2, 5, 7, 0, 1});
  CHECK(inbox.restarts() == 1);
  CHECK(health.rejected_count() == 8);
  send(status(0, 1000000));  // an old one is still out of order
  pump();
  CHECK(health.count(Reject::OutOfOrder) == 2);
  CHECK(health.received_count() == 15);
  CHECK(health.rejected_count() == 9);

  // Health goes out as health_t and decodes on the other side.
  health_t h = health.to_lcm(clock.now_utime, 1);
  CHECK(h.rejected == 9);
  CHECK(h.num_reasons == 7);
  std::vector<health_t> seen;
  Health h2("monitor");
  MessageClock c2;
  Inbox<health_t> hin(lcm, ch.health(), h2, c2, [&](const health_t& m) { seen.push_back(m); });
  REQUIRE(publish(lcm, ch.health(), h) == 0);
  pump();
  REQUIRE(seen.size() == 1);
  CHECK(seen[0].node == "test-node");
  CHECK(seen[0].reason_counts.size() == 7);
}

TEST_CASE("hostile lengths sent over memq neither crash nor allocate: counted as bad_length or oversized", "[runtime]") {
  lcm::LCM lcm("memq://");
  Health health("test-node");
  MessageClock clock;
  int handled = 0;
  Inbox<health_t> inbox(lcm, "H", health, clock, [&](const health_t&) { ++handled; });
  health_t h{};
  h.utime = 1;
  h.seq = 1;
  h.node = "n";
  h.num_reasons = 0;
  std::vector<uint8_t> b = encode(h);
  std::vector<uint8_t> zero = b;
  put_i32(zero, 24, 0);  // zero string length: LCM 1.3 throws from handle() on this
  lcm.publish("H", zero.data(), static_cast<unsigned>(zero.size()));
  std::vector<uint8_t> huge = b;
  put_i32(huge, 24 + 4 + 2 + 24, 100000000);  // num_reasons after node "n\0" and three counters
  lcm.publish("H", huge.data(), static_cast<unsigned>(huge.size()));
  while (lcm.handleTimeout(0) > 0) {
  }
  CHECK(handled == 0);
  CHECK(health.count(Reject::BadLength) == 1);
  CHECK(health.count(Reject::Oversized) == 1);
}
