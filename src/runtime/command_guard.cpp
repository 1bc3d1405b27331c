#include "vgrip/runtime/command_guard.hpp"

#include <cmath>
#include <stdexcept>

namespace vgrip::runtime {

std::function<msgs::Reject(const arm_command_t&, std::string*)> command_guard(const CommandGuardConfig& cfg,
                                                                             std::function<std::int64_t()> now_utime) {
  if (!(cfg.window_s > 0) || !std::isfinite(cfg.window_s))
    throw std::invalid_argument("command window " + std::to_string(cfg.window_s) + " s: must be positive");
  const std::int64_t window_us = std::llround(cfg.window_s * 1e6);
  return [key = cfg.key, window_us, now = std::move(now_utime)](const arm_command_t& m, std::string* detail) {
    if (key && !msgs::verify(m, *key)) {
      *detail = "arm command seq " + std::to_string(m.seq) +
                (m.auth_size == 0 ? ": unsigned" : ": its authentication tag does not verify");
      return msgs::Reject::Unauthenticated;
    }
    const std::int64_t t = now(), d = m.utime - t;
    if (d < -window_us || d > window_us) {
      *detail = "arm command seq " + std::to_string(m.seq) + " stamped " + std::to_string(d / 1000) +
                " ms from the arm's clock (window +-" + std::to_string(window_us / 1000) + " ms)";
      return msgs::Reject::Stale;
    }
    return msgs::Reject::None;
  };
}

}  // namespace vgrip::runtime
