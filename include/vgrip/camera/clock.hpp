// The cell's clock: CLOCK_REALTIME in microseconds. Every node stamps `utime` from it (a frame's exposure,
// an arm status, a health report, a log record), so times from different processes and machines compare,
// given the machines' clocks are synchronised (PTP or NTP). It lives here, low, because an image's exposure
// time is the first thing stamped with it.
#pragma once

#include <cstdint>

namespace vgrip {

/// CLOCK_REALTIME, microseconds since the Unix epoch.
std::int64_t realtime_now_us();

}  // namespace vgrip
