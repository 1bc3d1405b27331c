// Forwards LCM traffic from one LCM instance to another with faults injected per channel: loss, fixed
// and random delay, latency spikes, duplication, reordering and outages. `vgrip relay` runs it between
// two LCM URLs (nodes of one cell on two multicast groups); the conveyor demo runs it between two memq
// buses in one process, on simulation time, for deterministic fault scenarios.
#pragma once

#include <lcm/lcm.h>

#include <cstdint>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace vgrip::msgs {

struct FaultSpec {
  double drop = 0;            ///< probability that a message is lost
  double delay_s = 0;         ///< every message this much later
  double jitter_s = 0;        ///< plus a uniform random delay in [0, jitter_s]
  double spike_prob = 0;      ///< probability that a message is held spike_s longer (a latency spike)
  double spike_s = 0;
  double duplicate = 0;       ///< probability that a message is sent twice
  double reorder = 0;         ///< probability that a message is held back and sent after the next one
  double outage_from_s = -1;  ///< every message of the relay clock's [from, to) is lost (from < 0: none)
  double outage_to_s = -1;
  bool clean() const;
  /// Throws std::invalid_argument naming a probability outside [0, 1] or a negative time.
  void validate() const;
};

/// "CHANNEL_REGEX:key=value,key=value" (keys: drop, delay, jitter, spike, spike_prob, dup, reorder,
/// outage=FROM-TO; times in seconds), as `--fault` takes it. Throws std::invalid_argument.
std::pair<std::string, FaultSpec> parse_fault(const std::string& text);

struct RelayCounts {
  std::int64_t received = 0, forwarded = 0, dropped = 0, duplicated = 0, reordered = 0, delayed = 0;
};

class Relay {
 public:
  /// Forwards the channels matching `channels` (an LCM regular expression) from `from` to `to`. A channel
  /// takes the faults of the first pattern in `faults` that matches it whole, none if none does. `now`
  /// is the relay's clock in seconds (wall or simulation time); `seed` fixes every random decision.
  Relay(lcm::LCM& from, lcm::LCM& to, const std::string& channels, std::vector<std::pair<std::string, FaultSpec>> faults,
        unsigned seed, std::function<double()> now);
  ~Relay();
  Relay(const Relay&) = delete;
  Relay& operator=(const Relay&) = delete;
  /// Sends what is due by now(); returns how many messages it sent.
  int poll();
  /// The next time something is due (infinity when nothing waits).
  double next_due() const;
  const std::map<std::string, RelayCounts>& counts() const { return counts_; }
  /// One line per channel: received, forwarded, dropped, ...
  std::string summary() const;

 private:
  struct Pending {
    double due;
    std::uint64_t order;
    std::string channel;
    std::vector<std::uint8_t> data;
  };
  static void on_c_message(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  void on_message(const std::string& channel, const std::uint8_t* data, std::size_t size);
  const FaultSpec& fault_of(const std::string& channel);
  void queue(double due, const std::string& channel, std::vector<std::uint8_t> data);

  lcm_t* from_;
  lcm::LCM& to_;
  std::vector<std::pair<std::string, FaultSpec>> faults_;
  std::map<std::string, const FaultSpec*> fault_cache_;
  std::mt19937_64 rng_;
  std::function<double()> now_;
  lcm_subscription_t* sub_ = nullptr;
  std::vector<Pending> pending_;
  std::map<std::string, Pending> held_;  ///< per channel: a message held back to be sent after the next
  std::map<std::string, RelayCounts> counts_;
  std::uint64_t order_ = 0;
};

}  // namespace vgrip::msgs
