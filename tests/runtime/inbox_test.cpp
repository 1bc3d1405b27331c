#include <catch2/catch.hpp>
#include <lcm/lcm-cpp.hpp>

#include <limits>

#include "../support/sample_messages.hpp"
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

void pump(lcm::LCM& lcm) {
  while (lcm.handleTimeout(0) > 0) {
  }
}

// An inbox of arm status on memq with a scripted receiver clock.
struct StatusInbox {
  lcm::LCM lcm{"memq://"};
  Channels ch{"TEST_"};
  BusAuth auth;
  Health health{"test-node"};
  MessageClock clock;
  std::int64_t steady = 0;
  std::vector<std::int64_t> got;
  std::unique_ptr<Inbox<arm_status_t>> inbox;
  explicit StatusInbox(BusAuth a = BusAuth::insecure(), std::int64_t max_age_us = 0) : auth(std::move(a)) {
    InboxConfig cfg;
    cfg.max_age_us = max_age_us;
    cfg.steady_us = [this] { return steady; };
    inbox = std::make_unique<Inbox<arm_status_t>>(lcm, auth, ch.arm_status(), health, clock, [this](const arm_status_t& m) {
      if (m.seq == 66) throw std::runtime_error("handler failed on purpose");
      got.push_back(m.seq);
    }, cfg);
  }
  void send(const arm_status_t& m, std::int64_t dt_us = 4000) {
    steady += dt_us;
    REQUIRE(publish(lcm, auth, ch.arm_status(), m) == 0);
    pump(lcm);
  }
  void send_raw(const std::vector<uint8_t>& b) {
    steady += 4000;
    lcm.publish(ch.arm_status(), b.data(), static_cast<unsigned>(b.size()));
    pump(lcm);
  }
};

}  // namespace

TEST_CASE("inbox: good messages through, every malformed, duplicate, old or stale one counted per input", "[runtime]") {
  StatusInbox in(BusAuth::insecure(), 100000);
  in.send(status(1, 1000000));  // begins the stream: held until the next one follows it
  in.send(status(2, 1010000));
  in.send(status(3, 1014000));
  CHECK(in.got == std::vector<std::int64_t>{2, 3});
  CHECK(in.health.rejected_count() == 0);  // a stream's beginning is not a fault

  const std::vector<uint8_t> good = encode(status(4, 1020000));
  in.send_raw({good.begin(), good.begin() + 20});  // truncated
  std::vector<uint8_t> fp = good;
  fp[0] ^= 1;
  in.send_raw(fp);  // another type's fingerprint
  features_t f{};
  in.send_raw(encode(f));  // another type's payload
  arm_status_t nan = status(4, 1020000);
  nan.q[0] = NAN;
  in.send(nan);
  in.send(status(3, 1014000));  // duplicate
  in.send(status(2, 1010000));  // out of order
  in.clock.advance(1300000);    // another input of the node moved its message clock on
  in.send(status(4, 1150000));  // in order on this channel, but 150 ms behind the clock: stale
  CHECK(in.got == std::vector<std::int64_t>{2, 3});
  CHECK(in.health.count(Reject::Truncated) == 1);
  CHECK(in.health.count(Reject::Fingerprint) == 2);
  CHECK(in.health.count(Reject::NotFinite) == 1);
  CHECK(in.health.count(Reject::Duplicate) == 1);
  CHECK(in.health.count(Reject::OutOfOrder) == 1);
  CHECK(in.health.count(Reject::Stale) == 1);

  // The node keeps running: the next good message goes through, a throwing handler is counted.
  in.send(status(5, 1310000));
  in.send(status(66, 1320000));
  in.send(status(67, 1330000));
  CHECK(in.got == std::vector<std::int64_t>{2, 3, 5, 67});
  CHECK(in.health.count(Reject::Handler) == 1);
  CHECK_THAT(in.health.last_error(), Catch::Contains("on purpose"));

  // Health goes out as health_t, per input, and decodes on the other side.
  const health_t h = in.health.to_lcm(in.clock.now(), 1);
  CHECK(h.rejected == in.health.rejected_count());
  REQUIRE(h.num_inputs == 1);
  CHECK(h.input_channel[0] == "TEST_VGRIP_ARM_STATUS");
  CHECK(h.input_accepted[0] == 5);  // the one its handler threw on included
  CHECK(h.input_last_utime[0] == 1330000);
  CHECK(h.num_drops == 7);  // truncated, fingerprint, not_finite, duplicate, out_of_order, stale, handler_error
  std::vector<health_t> seen;
  Health h2("monitor");
  MessageClock c2;
  Inbox<health_t> hin(in.lcm, in.auth, in.ch.health(), h2, c2, [&](const health_t& m) { seen.push_back(m); });
  REQUIRE(publish(in.lcm, in.auth, in.ch.health(), h) == 0);
  REQUIRE(publish(in.lcm, in.auth, in.ch.health(), in.health.to_lcm(in.clock.now() + 1, 2)) == 0);
  pump(in.lcm);
  REQUIRE(seen.size() == 1);  // the first began the stream
  CHECK(seen[0].node == "test-node");
  CHECK(seen[0].drop_reason.size() == 7);
}

TEST_CASE("inbox: a node with the cell's key takes only messages sealed with it, before anything else", "[runtime]") {
  const CellKey key = CellKey::random();
  StatusInbox in{BusAuth({key})};
  const BusAuth stranger({CellKey::random()}), plain;
  in.send(status(1, 1000000));
  in.send(status(2, 1004000));
  // Unsigned, sealed with another key, sealed for another channel, a seal with one byte changed: none
  // reaches the decoder, let alone the handler, and none moves the stream (a huge seq would otherwise).
  const auto raw = [&](const BusAuth& a, const std::string& ch, const arm_status_t& m) {
    in.send_raw(a.seal(ch, encode(m)));
  };
  raw(plain, in.ch.arm_status(), status(1000000, 1000000000000));
  raw(stranger, in.ch.arm_status(), status(1000001, 1000000000000));
  raw(in.auth, "TEST_VGRIP_FEATURES", status(1000002, 1000000000000));
  std::vector<uint8_t> bad = in.auth.seal(in.ch.arm_status(), encode(status(1000003, 1000000000000)));
  bad[30] ^= 4;
  in.send_raw(bad);
  in.send(status(3, 1008000));
  CHECK(in.got == std::vector<std::int64_t>{2, 3});
  CHECK(in.health.count(Reject::Unsigned) == 1);
  CHECK(in.health.count(Reject::UnknownKey) == 1);
  CHECK(in.health.count(Reject::Unauthenticated) == 2);
  CHECK(in.health.count(Reject::Held) == 0);  // none moved the stream
}

TEST_CASE("inbox: one far-future status (seq +1e6, utime +1e12 us) before or among the real ones changes nothing", "[runtime]") {
  for (const bool first : {true, false}) {
    DYNAMIC_SECTION((first ? "played before the real ones" : "played among them")) {
      StatusInbox in(BusAuth::insecure(), 200000);
      if (!first) {
        in.send(status(0, 1000000));
        in.send(status(1, 1004000));
      }
      in.send(status(1000000, 1000000000000 + 1000000));
      for (int i = 2; i < 10; ++i) in.send(status(i, 1000000 + 4000 * i));
      // Played first: the real stream begins at its second message (its first has nothing to follow);
      // played among them: nothing real is lost.
      const std::vector<std::int64_t> want = first ? std::vector<std::int64_t>{3, 4, 5, 6, 7, 8, 9}
                                                   : std::vector<std::int64_t>{1, 2, 3, 4, 5, 6, 7, 8, 9};
      CHECK(in.got == want);
      CHECK(in.clock.now() == 1000000 + 4000 * 9);  // and the clock never saw the future: nothing is stale
      CHECK(in.health.count(Reject::Stale) == 0);
      CHECK(in.health.count(Reject::OutOfOrder) == 0);
      // A corrupted utime alone, or a corrupted seq alone, is held too.
      in.send(status(10, 1000000000000));
      in.send(status(1000000000, 1000000 + 4000 * 11));
      in.send(status(12, 1000000 + 4000 * 12));
      CHECK(in.got.back() == 12);
      CHECK(in.inbox->resyncs() == 0);
    }
  }
}

TEST_CASE("inbox: a sender that restarts (seq and clock begin again) is taken back after a quiet spell", "[runtime]") {
  StatusInbox in;
  for (int i = 0; i < 5; ++i) in.send(status(100 + i, 60000000 + 4000 * i));
  REQUIRE(in.got.size() == 4);
  // The simulator restarts: seq 0, utime 0 again. At first these look old and are dropped ...
  in.send(status(0, 4000), 50000);
  in.send(status(1, 8000));
  CHECK(in.got.size() == 4);
  CHECK(in.health.count(Reject::OutOfOrder) == 2);
  // ... once nothing was accepted for 0.2 s (the receiver's clock), the next two re-synchronise it.
  in.send(status(2, 12000), 150000);
  in.send(status(3, 16000));
  CHECK(in.got.back() == 3);
  CHECK(in.inbox->resyncs() == 1);
  CHECK(in.health.resyncs(in.ch.arm_status()) == 1);
  CHECK(in.clock.now() == 16000);  // the node's clock went back with it
  // A stream that jumps ahead (a sender down for a while) moves once the next message confirms it.
  in.send(status(50000, 600000000));
  in.send(status(50001, 600004000));
  CHECK(in.got.back() == 50001);
  CHECK(in.inbox->resyncs() == 2);
}

TEST_CASE("hostile lengths sent over memq neither crash nor allocate: counted as bad_length or oversized", "[runtime]") {
  lcm::LCM lcm("memq://");
  Health health("test-node");
  MessageClock clock;
  int handled = 0;
  Inbox<health_t> inbox(lcm, BusAuth::insecure(), "H", health, clock, [&](const health_t&) { ++handled; });
  health_t h{};
  h.utime = 1;
  h.seq = 1;
  h.node = "n";
  h.num_reasons = 0;
  std::vector<uint8_t> b = encode(h);
  std::vector<uint8_t> zero = b;
  samples::put_i32(zero, 24, 0);  // zero string length: LCM 1.3 throws from handle() on this
  lcm.publish("H", zero.data(), static_cast<unsigned>(zero.size()));
  std::vector<uint8_t> huge = b;
  samples::put_i32(huge, 24 + 4 + 2 + 24, 100000000);  // num_reasons after node "n\0" and three counters
  lcm.publish("H", huge.data(), static_cast<unsigned>(huge.size()));
  pump(lcm);
  CHECK(handled == 0);
  CHECK(health.count(Reject::BadLength) == 1);
  CHECK(health.count(Reject::Oversized) == 1);
}

TEST_CASE("stream order at the int64 boundary: no overflow, a seq near the end is a jump, never a wrap", "[runtime]") {
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max(), kMin = std::numeric_limits<std::int64_t>::min();
  CHECK(saturating_sub(kMax, -1) == kMax);
  CHECK(saturating_sub(kMin, 1) == kMin);
  CHECK(saturating_sub(kMax, kMin) == kMax);
  CHECK(saturating_sub(5, 7) == -2);
  std::string why;
  StreamOrder o;
  CHECK(o.take(kMax - 2, 100, 0, &why) == StreamOrder::Verdict::Starting);
  CHECK(o.take(kMax - 1, 200, 1, &why) == StreamOrder::Verdict::Accept);
  CHECK(o.take(kMax, 300, 2, &why) == StreamOrder::Verdict::Accept);
  // What would come after INT64_MAX in two's complement is INT64_MIN: older, not next.
  CHECK(o.take(kMin, 400, 3, &why) == StreamOrder::Verdict::OutOfOrder);
  CHECK(o.take(kMax, 500, 4, &why) == StreamOrder::Verdict::Duplicate);
  StreamOrder u;
  CHECK(u.take(0, kMin, 0, &why) == StreamOrder::Verdict::Starting);
  CHECK(u.take(1, kMin + 1, 0, &why) == StreamOrder::Verdict::Accept);
  CHECK(u.take(2, kMax, 0, &why) == StreamOrder::Verdict::Held);  // a utime jump of 2^64 us, saturated
  CHECK_THAT(why, Catch::Contains("jumps ahead"));
  // Arm commands: no window ahead, never back, whatever the quiet spell.
  StreamOrder strict(OrderConfig::strict());
  CHECK(strict.take(5, 10, 0, &why) == StreamOrder::Verdict::Accept);
  CHECK(strict.take(kMax - 5, 10, 0, &why) == StreamOrder::Verdict::Accept);
  CHECK(strict.take(6, 20, kMax, &why) == StreamOrder::Verdict::OutOfOrder);
  CHECK_THROWS_AS(StreamOrder(OrderConfig{0, 0, 0}), std::invalid_argument);
}
