// Minimal timing harness: calls a function in a loop long enough to time, repeats, keeps the median.
#pragma once

#include <functional>

namespace vgrip::bench {

/// Median over `repeats` of the time per call of fn, in nanoseconds, each repeat lasting about min_time_s.
/// fn returns a value that is accumulated so the optimiser cannot drop the work.
double time_per_call_ns(const std::function<double()>& fn, double min_time_s, int repeats = 5);

}  // namespace vgrip::bench
