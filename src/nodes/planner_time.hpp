// Message time for the planner's two source files: utimes are integers of microseconds; settings are
// seconds. Steps and ages are integer utime differences, turned into seconds only where they scale a rate.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>

namespace vgrip::nodes::planner_time {

using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
/// A utime as the predictors' time in seconds.
inline double seconds(std::int64_t utime) { return static_cast<double>(utime) * 1e-6; }
/// A setting in seconds as microseconds of message time.
inline std::int64_t us(double s) { return std::llround(s * 1e6); }
/// A utime difference as seconds.
inline double duration_s(std::int64_t dt_us) { return static_cast<double>(dt_us) / 1e6; }

}  // namespace vgrip::nodes::planner_time
