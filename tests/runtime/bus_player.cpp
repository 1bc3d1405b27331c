// A test peer that plays a recorded run's inputs to live nodes the way the faults of issue 20 were
// found: before the recording's real messages, on each channel played, an optional hostile burst built
// from that channel's first message (truncations, int32 lengths of -1, 2^31-1 and 1e8 over the first
// 256 bytes, 60 byte corruptions, another type's payload, duplicates; the corrupted ones half sealed
// with the cell's key, as a faulty sender would, half not, as an attacker would) and an optional forged
// far-future copy (seq + 1e6, utime + 1e12 us, sealed); then a quiet spell; then the real messages at
// the pace of their utime. It watches the nodes' outputs and prints, per watched channel, how long after
// the real traffic began the first output that answers real traffic came (features of a real stereo
// pair, a command stamped with a real arm status's time, a grip status in TRACK), or "never". Channels
// given to --attack-only get the forged and hostile messages but none of their real ones (a live node
// publishes those).
// Usage: bus_player --log run.log --url URL --key-file K --play C1,C2 [--attack-only C3] [--watch C4,C5]
//                   [--forge] [--burst] [--quiet 0.3] [--seconds 3] [--seed 1]
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <algorithm>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "../support/sample_messages.hpp"
#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/convert.hpp"

namespace {
using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;
constexpr std::int64_t kSeqAhead = 1000000, kUtimeAhead = 1000000000000;

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) v.push_back(x);
  return v;
}

std::int64_t be64(const Bytes& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | b[at + i];
  return static_cast<std::int64_t>(v);
}
void put64(Bytes& b, std::size_t at, std::int64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (56 - 8 * i));
}

struct Played {
  std::string channel;
  Bytes encoding;  // the LCM encoding, seal removed
};

// The nodes' outputs: when the first one answering real traffic came.
struct Watch {
  const vgrip::msgs::BusAuth* auth;
  std::map<std::string, Clock::time_point> first;
  Clock::time_point real_start{};
  bool real = false;
  static void on(const lcm_recv_buf_t* rb, const char* channel, void* self) {
    auto* w = static_cast<Watch*>(self);
    int n = 0;
    std::string why;
    if (!w->real || w->first.count(channel)) return;
    if (w->auth->open(channel, rb->data, static_cast<int>(rb->data_size), &n, &why) != vgrip::msgs::Reject::None) return;
    vgrip::features_t f;
    if (vgrip::msgs::decode(rb->data, n, f, {}) == vgrip::msgs::Reject::None) {
      if (f.images_seq < kSeqAhead / 2 && f.utime < kUtimeAhead / 2) w->first[channel] = Clock::now();
      return;
    }
    vgrip::arm_command_t c;
    if (vgrip::msgs::decode(rb->data, n, c, {}) == vgrip::msgs::Reject::None && c.utime < kUtimeAhead / 2) {
      w->first[channel] = Clock::now();
      return;
    }
    vgrip::grip_status_t g;  // the planner tracks the part: it took the live tracker's features
    if (vgrip::msgs::decode(rb->data, n, g, {}) == vgrip::msgs::Reject::None && g.phase == vgrip::grip_status_t::PHASE_TRACK)
      w->first[channel] = Clock::now();
  }
};

std::vector<Bytes> burst(const Bytes& enc, const std::string& channel, const Bytes& other_type, const vgrip::msgs::BusAuth& auth,
                         std::mt19937& rng) {
  std::vector<Bytes> out;
  int k = 0;
  const auto add = [&](Bytes b) { out.push_back(k++ % 2 ? auth.seal(channel, std::move(b)) : std::move(b)); };
  for (std::size_t n = 0; n < enc.size(); n += std::max<std::size_t>(1, enc.size() / 16)) add(Bytes(enc.begin(), enc.begin() + static_cast<long>(n)));
  const std::size_t step = enc.size() > 100000 ? 8 : 1;  // a stereo pair is 600 kB: fewer offsets
  for (std::int32_t v : {-1, 2147483647, 100000000})
    for (std::size_t at = 0; at + 4 <= std::min<std::size_t>(256, enc.size()); at += step) {
      Bytes b = enc;
      vgrip::samples::put_i32(b, at, v);
      add(std::move(b));
    }
  std::uniform_int_distribution<std::size_t> pos(0, enc.size() - 1);
  for (int i = 0; i < 60; ++i) {
    Bytes b = enc;
    b[pos(rng)] ^= static_cast<std::uint8_t>(1 + rng() % 255);
    add(std::move(b));
  }
  out.push_back(auth.seal(channel, other_type));
  for (int i = 0; i < 5; ++i) out.push_back(auth.seal(channel, enc));
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vgrip test: play a recording's inputs to live nodes, with forged and hostile messages first"};
  std::string log_path, url, key_file, play_s, watch_s, attack_s;
  bool forge = false, hostile = false;
  double quiet_s = 0.3, seconds = 3;
  unsigned seed = 1;
  app.add_option("--log", log_path)->required();
  app.add_option("--url", url)->required();
  app.add_option("--key-file", key_file)->required();
  app.add_option("--play", play_s, "channels to play, comma-separated")->required();
  app.add_option("--attack-only", attack_s, "channels that get the forged and hostile messages, not their real ones");
  app.add_option("--watch", watch_s, "output channels to watch, comma-separated");
  app.add_flag("--forge", forge, "a forged far-future copy of each channel's first message first");
  app.add_flag("--burst", hostile, "a hostile burst on each channel first");
  app.add_option("--quiet", quiet_s, "seconds between the forged or hostile part and the real messages");
  app.add_option("--seconds", seconds, "seconds of the recording to play (by message utime)");
  app.add_option("--seed", seed);
  CLI11_PARSE(app, argc, argv);
  const vgrip::msgs::BusAuth auth({vgrip::msgs::CellKey::from_file(key_file)});
  const std::vector<std::string> play = split(play_s), watch = split(watch_s), attack_only = split(attack_s);
  const auto listed = [](const std::vector<std::string>& v, const std::string& c) { return std::find(v.begin(), v.end(), c) != v.end(); };

  lcm::LogFile in(log_path, "r");
  if (!in.good()) return std::fprintf(stderr, "bus_player: cannot read %s\n", log_path.c_str()), 2;
  std::vector<Played> msgs;
  while (const lcm::LogEvent* ev = in.readNextEvent()) {
    if (!listed(play, ev->channel) && !listed(attack_only, ev->channel)) continue;
    const auto* p = static_cast<const std::uint8_t*>(ev->data);
    int n = ev->datalen;
    if (vgrip::msgs::has_seal(p, n)) n -= vgrip::msgs::kSealBytes;
    msgs.push_back({ev->channel, Bytes(p, p + n)});
  }
  if (msgs.empty()) return std::fprintf(stderr, "bus_player: nothing to play on %s\n", play_s.c_str()), 2;
  lcm::LCM lcm(url);
  if (!lcm.good()) return std::fprintf(stderr, "bus_player: cannot open %s\n", url.c_str()), 2;
  Watch w{&auth, {}, {}, false};
  for (const std::string& c : watch) lcm_subscribe(lcm.getUnderlyingLCM(), c.c_str(), &Watch::on, &w);
  const auto send = [&](const std::string& ch, const Bytes& b) {
    lcm.publish(ch, b.data(), static_cast<unsigned>(b.size()));
    while (lcm.handleTimeout(0) > 0) {
    }
  };

  std::mt19937 rng(seed);
  std::map<std::string, const Played*> firsts;
  for (const Played& m : msgs) firsts.emplace(m.channel, &m);
  int sent_bad = 0;
  for (const auto& [ch, m] : firsts) {
    if (hostile) {
      const auto other = std::find_if(msgs.begin(), msgs.end(), [&](const Played& x) { return x.channel != ch; });
      const Bytes other_type = other != msgs.end() ? other->encoding : Bytes(m->encoding.begin(), m->encoding.begin() + 24);
      for (const Bytes& b : burst(m->encoding, ch, other_type, auth, rng)) {
        send(ch, b);
        ++sent_bad;
        std::this_thread::sleep_for(std::chrono::microseconds(m->encoding.size() > 100000 ? 2000 : 50));
      }
    }
    if (forge) {
      Bytes f = m->encoding;
      put64(f, 8, be64(f, 8) + kUtimeAhead);
      put64(f, 16, be64(f, 16) + kSeqAhead);
      send(ch, auth.seal(ch, f));
      ++sent_bad;
    }
  }
  std::fprintf(stderr, "bus_player: %d forged or hostile messages sent; %.1f s quiet, then the recording\n", sent_bad, quiet_s);
  const auto quiet_until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(quiet_s));
  while (Clock::now() < quiet_until) lcm.handleTimeout(10);

  const auto first_real = std::find_if(msgs.begin(), msgs.end(), [&](const Played& m) { return listed(play, m.channel); });
  if (first_real == msgs.end()) return std::fprintf(stderr, "bus_player: nothing real to play\n"), 2;
  const std::int64_t u0 = be64(first_real->encoding, 8);
  w.real = true;
  w.real_start = Clock::now();
  int played = 0;
  for (const Played& m : msgs) {
    if (!listed(play, m.channel)) continue;
    const std::int64_t du = be64(m.encoding, 8) - u0;
    if (du > static_cast<std::int64_t>(seconds * 1e6)) break;
    const auto due = w.real_start + std::chrono::microseconds(du);
    while (Clock::now() < due) lcm.handleTimeout(1);
    send(m.channel, auth.seal(m.channel, m.encoding));
    ++played;
  }
  const auto until = Clock::now() + std::chrono::milliseconds(300);
  while (Clock::now() < until) lcm.handleTimeout(10);
  std::printf("played %d real messages over %.1f s\n", played, seconds);
  for (const std::string& c : watch) {
    const auto it = w.first.find(c);
    if (it == w.first.end())
      std::printf("recovered %s never\n", c.c_str());
    else
      std::printf("recovered %s %.1f ms\n", c.c_str(), std::chrono::duration<double, std::milli>(it->second - w.real_start).count());
  }
  return 0;
}
