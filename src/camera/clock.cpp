#include "vgrip/camera/clock.hpp"

#include <ctime>

namespace vgrip {

std::int64_t realtime_now_us() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

}  // namespace vgrip
