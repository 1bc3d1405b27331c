#include "vgrip/runtime/command_guard.hpp"

#include <cmath>
#include <stdexcept>

#include "vgrip/arm_command_t.hpp"
#include "vgrip/runtime/order.hpp"

namespace vgrip::runtime {

std::function<msgs::Reject(const arm_command_t&, std::string*)> command_guard(const CommandGuardConfig& cfg,
                                                                             std::function<std::int64_t()> now_utime) {
  if (!(cfg.window_s > 0) || !std::isfinite(cfg.window_s))
    throw std::invalid_argument("command window " + std::to_string(cfg.window_s) + " s: must be positive");
  const std::int64_t window_us = std::llround(cfg.window_s * 1e6);
  return [window_us, now = std::move(now_utime)](const arm_command_t& m, std::string* detail) {
    const std::int64_t t = now(), d = saturating_sub(m.utime, t);
    if (d < -window_us || d > window_us) {
      *detail = "arm command seq " + std::to_string(m.seq) + " stamped " + std::to_string(d / 1000) +
                " ms from the arm's clock (window +-" + std::to_string(window_us / 1000) + " ms)";
      return msgs::Reject::Stale;
    }
    if (saturating_sub(m.seq, t) > window_us) {
      *detail = "arm command seq " + std::to_string(m.seq) + " is ahead of the arm's clock (" + std::to_string(t) +
                " us): no planner counts that fast, and it would shut out every later command";
      return msgs::Reject::Invalid;
    }
    return msgs::Reject::None;
  };
}

}  // namespace vgrip::runtime
