#include "relay_command.hpp"

#include <poll.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "report_errors.hpp"
#include "stop_signal.hpp"
#include "vgrip/msgs/relay.hpp"

namespace vgrip::apps {

namespace {
struct RelayArgs {
  std::string from, to, channels = ".*", back;
  std::vector<std::string> faults;
  unsigned seed = 1;
  double duration = 0;
};

int run_relay(const RelayArgs& a) {
  if (a.from == a.to) throw std::invalid_argument("--from and --to are the same URL: the relay would feed itself");
  std::vector<std::pair<std::string, msgs::FaultSpec>> faults;
  for (const std::string& f : a.faults) faults.push_back(msgs::parse_fault(f));
  lcm::LCM from(a.from), to(a.to);
  if (!from.good()) throw std::runtime_error("cannot open LCM at '" + a.from + "'");
  if (!to.good()) throw std::runtime_error("cannot open LCM at '" + a.to + "'");
  catch_stop_signals();
  const auto t0 = std::chrono::steady_clock::now();
  const auto now = [t0] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  msgs::Relay forward(from, to, a.channels, faults, a.seed, now);
  std::unique_ptr<msgs::Relay> backward;
  if (!a.back.empty()) backward = std::make_unique<msgs::Relay>(to, from, a.back, faults, a.seed + 1000, now);
  std::fprintf(stderr, "relay: %s -> %s (%s)%s, %zu fault rules\n", a.from.c_str(), a.to.c_str(), a.channels.c_str(),
               a.back.empty() ? "" : (", back: " + a.back).c_str(), faults.size());
  double next_report = 5;
  while (!stop_requested() && (a.duration <= 0 || now() < a.duration)) {
    double due = forward.next_due();
    if (backward) due = std::min(due, backward->next_due());
    const int wait_ms = std::isfinite(due) ? std::clamp(static_cast<int>(std::ceil((due - now()) * 1e3)), 0, 50) : 50;
    pollfd fds[2] = {{from.getFileno(), POLLIN, 0}, {to.getFileno(), POLLIN, 0}};
    if (::poll(fds, 2, wait_ms) > 0) {
      if (fds[0].revents & POLLIN) from.handle();
      if (fds[1].revents & POLLIN) to.handle();
    }
    forward.poll();
    if (backward) backward->poll();
    if (now() >= next_report) {
      next_report += 5;
      std::fprintf(stderr, "relay: t = %.0f s\n%s%s", now(), forward.summary().c_str(), backward ? backward->summary().c_str() : "");
    }
  }
  std::fprintf(stderr, "relay: stopped\n%s%s", forward.summary().c_str(), backward ? backward->summary().c_str() : "");
  return 0;
}
}  // namespace

void add_relay_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RelayArgs>();
  CLI::App* c = app.add_subcommand("relay", "Forward LCM traffic between two URLs, with faults injected per channel");
  c->add_option("--from", a->from, "LCM URL to read from")->required();
  c->add_option("--to", a->to, "LCM URL to publish on")->required();
  c->add_option("--channels", a->channels, "channels forwarded from --from to --to (LCM regular expression)");
  c->add_option("--back", a->back, "channels forwarded the other way, from --to to --from (e.g. the arm commands)");
  c->add_option("--fault", a->faults, "CHANNEL_REGEX:drop=P,delay=S,jitter=S,spike=S,spike_prob=P,dup=P,reorder=P,outage=FROM-TO (repeatable)");
  c->add_option("--seed", a->seed, "seed of every random fault decision");
  c->add_option("--duration", a->duration, "wall seconds to run (default: until SIGTERM)");
  c->callback([a, &exit_code] { exit_code = report_errors("relay", [&] { return run_relay(*a); }); });
}

}  // namespace vgrip::apps
