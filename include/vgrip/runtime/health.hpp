// A node's health: messages received, rejected (by reason) and late, the last error, logged once
// per reason, published as health_t.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "vgrip/health_t.hpp"
#include "vgrip/msgs/wire.hpp"

namespace vgrip::runtime {

class Health {
 public:
  explicit Health(std::string node) : node_(std::move(node)) {}
  void received() { ++received_; }
  /// Counts a rejection; the first of each reason is logged as a warning with its detail.
  void reject(msgs::Reject why, const std::string& channel, const std::string& detail);
  void late() { ++late_; }
  std::int64_t received_count() const { return received_; }
  std::int64_t rejected_count() const { return rejected_; }
  std::int64_t count(msgs::Reject why) const;
  const std::string& last_error() const { return last_error_; }
  health_t to_lcm(std::int64_t utime, std::int64_t seq) const;

 private:
  std::string node_;
  std::int64_t received_ = 0, rejected_ = 0, late_ = 0;
  std::map<msgs::Reject, std::int64_t> reasons_;
  std::string last_error_;
};

}  // namespace vgrip::runtime
