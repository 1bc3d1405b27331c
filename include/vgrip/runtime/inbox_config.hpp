// How an Inbox (runtime/inbox.hpp) checks and orders its input: the caps of the wire check, the order's
// windows, the age beyond which a message is stale, the receiver's own clock. Apart from the Inbox so
// that node configurations can hold one without the message types.
#pragma once

#include <cstdint>
#include <functional>

#include "vgrip/msgs/reject.hpp"
#include "vgrip/runtime/order.hpp"

namespace vgrip::runtime {

/// The receiver's own monotonic clock, us (steady_clock).
std::int64_t steady_now_us();

struct InboxConfig {
  msgs::WireLimits limits;
  OrderConfig order;
  std::int64_t max_age_us = 0;  ///< > 0: drop messages older than clock - max_age_us as stale
  /// The receiver's clock for the order's quiet spell (tests script it); default steady_now_us.
  std::function<std::int64_t()> steady_us;
};

}  // namespace vgrip::runtime
