// A node's health: messages received, rejected (by reason, per input) and late, re-synchronisations per
// input, the last error; the first rejection of each reason on each input is logged, every
// re-synchronisation too. Published as health_t.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include "vgrip/msgs/reject.hpp"

namespace vgrip {
class health_t;
}

namespace vgrip::runtime {

class Health {
 public:
  explicit Health(std::string node) : node_(std::move(node)) {}
  void received() { ++received_; }
  /// Names an input, so that it is reported (as stalled, say) before its first message.
  void input(const std::string& channel);
  /// A message on channel reached its handler; steady_us: the receiver's own clock then.
  void accepted(const std::string& channel, std::int64_t utime, std::int64_t steady_us);
  /// Counts a rejection; the first of each reason on each input is logged as a warning with its detail.
  void reject(msgs::Reject why, const std::string& channel, const std::string& detail);
  /// The input's stream moved by a confirmed jump or went back (logged).
  void resynced(const std::string& channel, const std::string& detail);
  void late() { ++late_; }
  /// Counts something the node itself could not do, by name ("unpaired", "source_ended": what no Reject
  /// of an input says), reported among health_t's reasons; the first of each name is logged with its detail
  /// unless the caller logs them itself (log false).
  void event(const std::string& what, const std::string& detail, bool log = true);
  std::int64_t event_count(const std::string& what) const;
  std::int64_t received_count() const { return received_; }
  std::int64_t rejected_count() const { return rejected_; }
  std::int64_t count(msgs::Reject why) const;
  std::int64_t count(const std::string& channel, msgs::Reject why) const;
  std::int64_t resyncs(const std::string& channel) const;
  const std::string& last_error() const { return last_error_; }
  /// "" when every input had a message accepted within after_us of steady_us, else which did not, since
  /// when and what was last dropped on it ("VGRIP_FEATURES: nothing accepted for 2.3 s (last drop: held)").
  std::string stalled(std::int64_t steady_us, std::int64_t after_us) const;
  health_t to_lcm(std::int64_t utime, std::int64_t seq) const;

 private:
  struct Input {
    std::int64_t accepted = 0, resyncs = 0, last_utime = 0, last_steady_us = INT64_MIN;
    msgs::Reject last_drop = msgs::Reject::None;
  };
  std::string node_;
  std::int64_t received_ = 0, rejected_ = 0, late_ = 0;
  std::map<msgs::Reject, std::int64_t> reasons_;
  std::map<std::string, std::int64_t> events_;
  std::map<std::pair<std::string, msgs::Reject>, std::int64_t> drops_;
  std::map<std::string, Input> inputs_;
  std::string last_error_;
};

}  // namespace vgrip::runtime
