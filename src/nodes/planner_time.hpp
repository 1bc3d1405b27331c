// Message time for the planner's two source files: utimes are integers of microseconds; settings are
// seconds. Steps and ages are integer utime differences, turned into seconds only where they scale a rate.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>

namespace vgrip::nodes::planner_time {

using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
/// A utime as the predictors' time in seconds.
inline double seconds(std::int64_t utime) { return static_cast<double>(utime) * 1e-6; }
/// A setting in seconds as microseconds of message time.
inline std::int64_t us(double s) { return std::llround(s * 1e6); }
/// Microseconds from utime b to utime a, saturated at the int64 limits: a forged or corrupted utime near
/// them gives a huge age, never an overflow.
inline std::int64_t since_us(std::int64_t a, std::int64_t b) {
  std::int64_t d;
  if (__builtin_sub_overflow(a, b, &d)) return a > b ? INT64_MAX : INT64_MIN;
  return d;
}
/// A utime difference as seconds.
inline double duration_s(std::int64_t dt_us) { return static_cast<double>(dt_us) / 1e6; }

}  // namespace vgrip::nodes::planner_time
