// The conveyor demo's LCM buses: without faults, simulator, tracker and planner share the nodes' bus;
// with faults, each gets a memq bus of its own, joined by four relays on simulation time (images to the
// tracker, arm status and truth to the planner, features to the planner, commands to the arm), so that
// every link carries its own faults. Private to the demo.
#pragma once

#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "vgrip/msgs/channels.hpp"
#include "vgrip/msgs/relay.hpp"

namespace vgrip::demo {

class DemoBuses {
 public:
  using Faults = std::vector<std::pair<std::string, msgs::FaultSpec>>;
  /// planner: the nodes' bus (the demo's LCM URL); faults empty: every node on it.
  DemoBuses(lcm::LCM& planner, Faults faults);
  lcm::LCM& sim() { return sim_ ? *sim_ : planner_; }
  lcm::LCM& tracker() { return tracker_ ? *tracker_ : planner_; }
  lcm::LCM& planner() { return planner_; }
  /// With faults: the relays between the buses, on the clock now() (seconds), their decisions from seed.
  void join(const msgs::Channels& ch, unsigned seed, std::function<double()> now);
  /// Delivers everything pending on every bus, through the relays, until all are quiet.
  void pump();
  std::string summary() const;  ///< what each relay did per channel ("" without faults)

 private:
  lcm::LCM& planner_;
  Faults faults_;
  std::unique_ptr<lcm::LCM> sim_, tracker_;
  std::vector<std::unique_ptr<msgs::Relay>> relays_;
};

}  // namespace vgrip::demo
