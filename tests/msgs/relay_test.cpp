#include <catch2/catch.hpp>
#include <lcm/lcm-cpp.hpp>

#include <string>
#include <vector>

#include "vgrip/msgs/relay.hpp"

using namespace vgrip::msgs;

namespace {
// Two memq buses joined by a relay on a clock the test sets; what arrives on the far side, in order.
struct Link {
  lcm::LCM a{"memq://"}, b{"memq://"};
  double now = 0;
  std::vector<std::string> got;
  Relay relay;
  lcm_subscription_t* sub;
  explicit Link(std::vector<std::pair<std::string, FaultSpec>> faults, unsigned seed = 3)
      : relay(a, b, "CH.*", std::move(faults), seed, [this] { return now; }) {
    sub = lcm_subscribe(b.getUnderlyingLCM(), "CH.*", &Link::on, this);
  }
  ~Link() { lcm_unsubscribe(b.getUnderlyingLCM(), sub); }
  static void on(const lcm_recv_buf_t* r, const char*, void* self) {
    static_cast<Link*>(self)->got.emplace_back(static_cast<const char*>(r->data), r->data_size);
  }
  void send(const std::string& channel, const std::string& text) {
    a.publish(channel, text.data(), static_cast<unsigned>(text.size()));
    while (a.handleTimeout(0) > 0) {
    }
    pump();
  }
  void pump() {
    relay.poll();
    while (b.handleTimeout(0) > 0) {
    }
  }
};
}  // namespace

TEST_CASE("relay: loss, delay, duplication, reordering and outages, per channel, seeded", "[msgs]") {
  SECTION("20 % loss on one channel, the other clean") {
    FaultSpec f;
    f.drop = 0.2;
    Link l({{"CH_LOSSY", f}});
    for (int i = 0; i < 1000; ++i) l.send("CH_LOSSY", std::to_string(i));
    for (int i = 0; i < 100; ++i) l.send("CH_CLEAN", "c" + std::to_string(i));
    const RelayCounts& c = l.relay.counts().at("CH_LOSSY");
    CHECK(c.received == 1000);
    CHECK(c.dropped == Approx(200).margin(40));  // binomial: sigma 12.6
    CHECK(c.forwarded == 1000 - c.dropped);
    CHECK(l.relay.counts().at("CH_CLEAN").forwarded == 100);
    CHECK(l.got.size() == static_cast<std::size_t>(1000 - c.dropped + 100));
    // The same seed drops the same messages.
    Link again({{"CH_LOSSY", f}});
    for (int i = 0; i < 1000; ++i) again.send("CH_LOSSY", std::to_string(i));
    CHECK(std::vector<std::string>(l.got.begin(), l.got.begin() + static_cast<long>(again.got.size())) == again.got);
  }
  SECTION("a fixed delay holds every message that long, in order") {
    FaultSpec f;
    f.delay_s = 0.05;
    Link l({{"CH.*", f}});
    l.send("CH", "1");
    l.now = 0.01;
    l.send("CH", "2");
    l.now = 0.049;
    l.pump();
    CHECK(l.got.empty());
    l.now = 0.05;
    l.pump();
    CHECK(l.got == std::vector<std::string>{"1"});
    l.now = 0.0601;
    l.pump();
    CHECK(l.got == std::vector<std::string>{"1", "2"});
  }
  SECTION("duplicates and reordering") {
    FaultSpec d;
    d.duplicate = 1;
    Link l({{"CH_DUP", d}});
    l.send("CH_DUP", "x");
    CHECK(l.got == std::vector<std::string>{"x", "x"});
    FaultSpec r;
    r.reorder = 1;
    Link o({{"CH", r}});
    for (const char* s : {"1", "2", "3", "4", "5"}) o.send("CH", s);
    CHECK(o.got == std::vector<std::string>{"2", "1", "4", "3"});
    o.now = 0.2;  // the last one held back goes out after 0.1 s alone: reordered, never lost
    o.pump();
    CHECK(o.got.back() == "5");
  }
  SECTION("an outage loses everything inside its window only") {
    FaultSpec f;
    f.outage_from_s = 1.0;
    f.outage_to_s = 2.0;
    Link l({{"CH", f}});
    for (int k = 0; k < 30; ++k) {
      l.now = 0.1 * k;
      l.send("CH", std::to_string(k));
    }
    CHECK(l.got.size() == 20);
    CHECK(l.relay.counts().at("CH").dropped == 10);
  }
}

TEST_CASE("relay: fault specifications as --fault takes them", "[msgs]") {
  const auto [ch, f] = parse_fault("VGRIP_FEATURES:drop=0.2,delay=0.01,jitter=0.005,dup=0.1,reorder=0.05,outage=3-4.5");
  CHECK(ch == "VGRIP_FEATURES");
  CHECK(f.drop == 0.2);
  CHECK(f.delay_s == 0.01);
  CHECK(f.jitter_s == 0.005);
  CHECK(f.duplicate == 0.1);
  CHECK(f.reorder == 0.05);
  CHECK(f.outage_from_s == 3.0);
  CHECK(f.outage_to_s == 4.5);
  const auto [ch2, s] = parse_fault("VGRIP_.*:spike=0.1");
  CHECK(ch2 == "VGRIP_.*");
  CHECK(s.spike_s == 0.1);
  CHECK(s.spike_prob == 0.05);  // a spike without its probability: one message in twenty
  CHECK_THROWS_WITH(parse_fault("VGRIP_FEATURES"), Catch::Contains("CHANNEL_REGEX:key=value"));
  CHECK_THROWS_WITH(parse_fault("X:drop=1.5"), Catch::Contains("a probability in [0, 1]"));
  CHECK_THROWS_WITH(parse_fault("X:delay=-1"), Catch::Contains(">= 0"));
  CHECK_THROWS_WITH(parse_fault("X:lose=0.1"), Catch::Contains("unknown key 'lose'"));
  CHECK_THROWS_WITH(parse_fault("X:drop=abc"), Catch::Contains("not a number"));
  CHECK_THROWS_WITH(parse_fault("X:outage=5-4"), Catch::Contains("TO > FROM"));
  CHECK_THROWS_WITH(parse_fault("[:drop=0.1"), Catch::Contains("not a regular expression"));
}
