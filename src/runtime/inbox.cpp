#include "vgrip/runtime/inbox.hpp"

namespace vgrip::runtime {

void run_guarded(Health& health, const std::string& channel, const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    health.reject(msgs::Reject::Handler, channel, e.what());
  } catch (...) {
    health.reject(msgs::Reject::Handler, channel, "unknown exception");
  }
}

std::int64_t steady_now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace vgrip::runtime
