#include "demo_buses.hpp"

namespace vgrip::demo {



DemoBuses::DemoBuses(lcm::LCM& planner, Faults faults) : planner_(planner), faults_(std::move(faults)) {
  if (faults_.empty()) return;
  sim_ = std::make_unique<lcm::LCM>("memq://");
  tracker_ = std::make_unique<lcm::LCM>("memq://");
}

void DemoBuses::join(const msgs::Channels& ch, unsigned seed, std::function<double()> now) {
  if (faults_.empty()) return;
  const auto relay = [&](lcm::LCM& from, lcm::LCM& to, const std::string& channels) {
    relays_.push_back(std::make_unique<msgs::Relay>(from, to, channels, faults_, seed++, now));
  };
  relay(sim(), tracker(), ch.stereo());
  relay(sim(), planner_, ch.arm_status() + "|" + ch.conveyor() + "|" + ch.sim_truth());
  relay(tracker(), planner_, ch.features());
  relay(planner_, sim(), ch.arm_command());
}

void DemoBuses::pump() {
  for (;;) {
    int n = 0;
    for (lcm::LCM* b : {&sim(), &tracker(), &planner_}) {
      while (b->handleTimeout(0) > 0) ++n;
      if (faults_.empty()) return;
    }
    for (auto& r : relays_) n += r->poll();
    if (n == 0) return;
  }
}

std::string DemoBuses::summary() const {
  std::string s;
  for (const auto& r : relays_) s += r->summary();
  return s;
}

}  // namespace vgrip::demo
