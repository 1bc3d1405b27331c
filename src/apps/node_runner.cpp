#include "node_runner.hpp"

#include <lcm/lcm.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "stop_signal.hpp"
#include "vgrip/msgs/log_recorder.hpp"
#include "vgrip/runtime/inbox.hpp"
#include "vgrip/runtime/lockstep.hpp"

namespace vgrip::apps {

namespace {
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// The log a file:// URL names, "" when the URL is not one to read from.
std::string replay_path(const std::string& url) {
  const std::string scheme = "file://";
  if (url.compare(0, scheme.size(), scheme) != 0) return "";
  const std::size_t q = url.find('?');
  const std::string opts = q == std::string::npos ? "" : url.substr(q + 1);
  if (opts.find("mode=w") != std::string::npos || opts.find("mode=a") != std::string::npos)
    throw std::invalid_argument("--lcm-url " + url + ": a log opened for writing cannot feed a node");
  return url.substr(scheme.size(), q == std::string::npos ? std::string::npos : q - scheme.size());
}

int replay(const NodeRun& r, const std::string& path, const std::function<std::function<std::string()>(lcm::LCM&)>& make) {
  lcm::LogFile in(path, "r");
  if (!in.good()) throw std::runtime_error("cannot read the LCM log " + path);
  lcm::LCM bus("memq://");
  if (!bus.good()) throw std::runtime_error("cannot open memq://");
  const auto status = make(bus);
  std::int64_t timestamp = 0;
  std::unique_ptr<msgs::LogRecorder> out;
  if (!r.replay_out.empty()) out = std::make_unique<msgs::LogRecorder>(bus, r.replay_out, r.outputs, [&] { return timestamp; });
  std::int64_t fed = 0, skipped = 0;
  const auto t0 = Clock::now();
  double next = 5;
  while (const lcm::LogEvent* ev = in.readNextEvent()) {
    if (stop_requested()) break;
    bool own = false;
    for (const std::string& c : r.outputs) own = own || ev->channel == c;
    if (own) {  // what the recorded run's own node published: the replayed node makes it anew
      ++skipped;
      continue;
    }
    timestamp = ev->timestamp;
    bus.publish(ev->channel, ev->data, static_cast<unsigned>(ev->datalen));
    ++fed;
    while (bus.handleTimeout(0) > 0) {
    }
    if (since(t0) >= next) {
      next += 5;
      std::fprintf(stderr, "%s replay: %lld messages fed; %s\n", r.name.c_str(), static_cast<long long>(fed), status().c_str());
    }
  }
  std::fprintf(stderr, "%s replay: %lld messages of %s fed (%lld of its own outputs left out) in %.1f s; %s\n",
               r.name.c_str(), static_cast<long long>(fed), path.c_str(), static_cast<long long>(skipped), since(t0),
               status().c_str());
  if (out) std::fprintf(stderr, "%s replay: %lld messages written to %s\n", r.name.c_str(), static_cast<long long>(out->written()), r.replay_out.c_str());
  return 0;
}

int live(const NodeRun& r, const std::function<std::function<std::string()>(lcm::LCM&)>& make) {
  if (!r.replay_out.empty()) throw std::invalid_argument("--replay-out needs a file:// --lcm-url to replay");
  lcm::LCM lcm(r.lcm_url);
  if (!lcm.good()) throw std::runtime_error("cannot open LCM at '" + r.lcm_url + "'");
  const auto status = make(lcm);
  std::unique_ptr<runtime::LockstepAcker> acker;
  if (r.lockstep) acker = std::make_unique<runtime::LockstepAcker>(lcm, r.key.auth, r.channels, r.name, r.stepping_channel);
  std::fprintf(stderr, "%s running on %s%s\n", r.name.c_str(), r.lcm_url.empty() ? "LCM's default URL" : r.lcm_url.c_str(),
               r.lockstep ? ", answering the simulator's lockstep" : "");
  const auto t0 = Clock::now();
  double next = 5;
  InsecureWarning warn(r.name, !r.key.auth.secure());
  while (!stop_requested() && (r.duration <= 0 || since(t0) < r.duration)) {
    lcm.handleTimeout(50);
    if (r.tick) r.tick();
    if (acker) acker->idle();
    warn.tick();
    r.key.poll();
    if (since(t0) >= next) {
      next += 5;
      std::fprintf(stderr, "%s: %s\n", r.name.c_str(), status().c_str());
    }
  }
  std::fprintf(stderr, "%s: stopped; %s\n", r.name.c_str(), status().c_str());
  return 0;
}
}  // namespace

void NodeArgs::add_to(CLI::App* c, const std::string& stepping_what) {
  c->add_option("--lcm-url", lcm_url, "LCM URL (default: LCM's own, UDP multicast with ttl=0); file://LOG replays a log");
  c->add_option("--channel-prefix", prefix, "prefix of every channel");
  c->add_option("--duration", duration, "wall seconds to run (default: until SIGTERM)");
  c->add_flag("--lockstep", lockstep, "answer each " + stepping_what + " on VGRIP_LOCKSTEP (for vgrip sim --lockstep)");
  c->add_option("--replay-out", replay_out, "with a file:// --lcm-url: the LCM log the replayed node's outputs go to");
  key.add_to(c);
}

NodeRun NodeArgs::run(const std::string& name, const msgs::Channels& channels, const std::string& stepping_channel,
                      std::vector<std::string> outputs) const {
  NodeRun r;
  r.name = name;
  r.lcm_url = lcm_url;
  r.replay_out = replay_out;
  r.duration = duration;
  r.lockstep = lockstep;
  r.key = key.load(name);
  r.channels = channels;
  r.stepping_channel = stepping_channel;
  r.outputs = std::move(outputs);
  return r;
}

std::string stalled_inputs(const runtime::Health& h) {
  const std::string s = h.stalled(runtime::steady_now_us(), 1000000);
  return s.empty() ? "" : " STALLED: " + s;
}

int run_node(const NodeRun& r, const std::function<std::function<std::string()>(lcm::LCM&)>& make) {
  catch_stop_signals();
  const std::string path = replay_path(r.lcm_url);
  return path.empty() ? live(r, make) : replay(r, path, make);
}

}  // namespace vgrip::apps
