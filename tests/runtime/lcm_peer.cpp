// A test peer for multi-process LCM tests: a source of features_t (with some junk packets, unsigned),
// a relay built on the guarded Inbox that republishes what it accepts and publishes its health, and a
// sink that checks order and reports what arrived; with --key-file all of it sealed with the cell's key.
#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <thread>

#include "vgrip/msgs/channels.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::int64_t wall_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

vgrip::features_t sample(std::int64_t seq) {
  vgrip::features_t f{};
  f.utime = 1000000 + seq * 5000;
  f.seq = seq;
  f.images_seq = seq;
  f.num_features = 3;
  f.features.resize(3);
  for (int i = 0; i < 3; ++i) {
    f.features[i].id = i;
    f.features[i].p_C1[2] = 0.4;
  }
  for (int i = 0; i < 16; i += 5) f.X_RF[i] = 1.0;  // identity
  f.quality = 1;
  f.status = vgrip::features_t::STATUS_OK;
  return f;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vgrip LCM test peer"};
  std::string role, url, in = "PEER_IN", out = "PEER_OUT", key_file;
  int count = 200, junk_every = 0;
  double rate = 200, timeout = 10;
  app.add_option("--role", role)->required()->check(CLI::IsMember({"source", "relay", "sink"}));
  app.add_option("--url", url);
  app.add_option("--in", in);
  app.add_option("--out", out);
  app.add_option("--count", count);
  app.add_option("--rate", rate);
  app.add_option("--junk-every", junk_every, "source: a malformed packet after every N messages");
  app.add_option("--timeout", timeout, "sink: seconds without traffic before giving up");
  app.add_option("--key-file", key_file, "the cell's key: seal what is sent, take only what is sealed with it");
  CLI11_PARSE(app, argc, argv);
  const vgrip::msgs::BusAuth auth = key_file.empty() ? vgrip::msgs::BusAuth::insecure()
                                                     : vgrip::msgs::BusAuth({vgrip::msgs::CellKey::from_file(key_file)});
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::fprintf(stderr, "lcm_peer: cannot open LCM at '%s'\n", url.c_str());
    return 3;
  }
  const vgrip::msgs::Channels ch;
  if (role == "source") {
    const auto period = std::chrono::microseconds(static_cast<long>(1e6 / rate));
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < count && !g_stop; ++i) {
      vgrip::msgs::publish(lcm, auth, in, sample(i));
      if (junk_every > 0 && i % junk_every == junk_every - 1) {
        std::vector<std::uint8_t> junk = vgrip::msgs::encode(sample(i));
        junk[8 + 24] = 0x7f;  // num_features now claims about 2^31 features: hostile
        lcm.publish(in, junk.data(), static_cast<unsigned>(junk.size()));
      }
      next += period;
      std::this_thread::sleep_until(next);
    }
    std::printf("source sent %d\n", count);
    return 0;
  }
  vgrip::runtime::Health health(role);
  vgrip::runtime::MessageClock clock;
  if (role == "relay") {
    vgrip::runtime::Inbox<vgrip::features_t> inbox(lcm, auth, in, health, clock,
                                                 [&](const vgrip::features_t& m) { vgrip::msgs::publish(lcm, auth, out, m); });
    std::int64_t last_health = wall_us(), hseq = 0;
    std::printf("relay ready\n");  // subscribed: the test may start the stream
    std::fflush(stdout);
    while (!g_stop) {
      lcm.handleTimeout(50);
      if (wall_us() - last_health > 200000) {  // health several times a second, so short tests see it
        vgrip::msgs::publish(lcm, auth, ch.health(), health.to_lcm(clock.now(), hseq++));
        last_health = wall_us();
      }
    }
    vgrip::msgs::publish(lcm, auth, ch.health(), health.to_lcm(clock.now(), hseq++));
    std::printf("relay accepted %lld rejected %lld\n", static_cast<long long>(inbox.accepted()),
                static_cast<long long>(health.rejected_count()));
    return 0;
  }
  // sink
  std::int64_t received = 0, last = -1, relay_rejected = 0, gaps = 0;
  bool ordered = true;
  vgrip::runtime::Inbox<vgrip::features_t> inbox(lcm, auth, out, health, clock, [&](const vgrip::features_t& m) {
    if (m.seq <= last) ordered = false;
    if (last >= 0 && m.seq != last + 1) ++gaps;
    last = m.seq;
    ++received;
  });
  vgrip::runtime::MessageClock hclock;
  vgrip::runtime::Health hhealth("sink-health");
  vgrip::runtime::Inbox<vgrip::health_t> hin(lcm, auth, ch.health(), hhealth, hclock, [&](const vgrip::health_t& h) {
    if (h.node == "relay") relay_rejected = std::max<std::int64_t>(relay_rejected, h.rejected);
  });
  std::int64_t quiet_since = wall_us();
  while (!g_stop && last < count - 1) {
    if (lcm.handleTimeout(100) > 0)
      quiet_since = wall_us();
    else if (wall_us() - quiet_since > static_cast<std::int64_t>(timeout * 1e6))
      break;
  }
  const auto until = wall_us() + 500000;  // collect the relay's last health reports
  while (wall_us() < until) lcm.handleTimeout(50);
  std::printf("sink received %lld last %lld gaps %lld ordered %d relay_rejected %lld rejected %lld\n",
              static_cast<long long>(received), static_cast<long long>(last), static_cast<long long>(gaps),
              ordered ? 1 : 0, static_cast<long long>(relay_rejected), static_cast<long long>(health.rejected_count()));
  return ordered && received > 0 ? 0 : 1;
}
