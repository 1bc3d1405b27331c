// The arm side's admission of arm commands (the simulator now, a robot driver later). Its Inbox has
// authenticated the command already (msgs/auth.hpp, the cell's key); the guard then takes it only if its
// utime lies within a window of the arm's own clock and its seq is not ahead of that clock, and the
// Inbox takes only a seq newer than the last accepted one (OrderConfig::strict: never back). The planner
// starts its seq at the arm's utime in us when it starts and counts up by one a command (far fewer than
// one a microsecond), so a restarted planner's seq is ahead of its predecessor's: the one jump the arm
// takes. A command whose seq is ahead of the arm's clock, which would shut out every later one, is
// refused. So a forged, replayed, reordered or stale command is counted in health_t and changes nothing.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "vgrip/msgs/reject.hpp"

namespace vgrip {
class arm_command_t;
}

namespace vgrip::runtime {

struct CommandGuardConfig {
  /// A command's utime must lie within +-window_s of the arm's clock (the planner stamps a command with
  /// the newest arm status or exposure it has seen, so a live command is a few samples behind at most).
  double window_s = 0.25;
};

/// The check for Inbox<arm_command_t>'s Admit, against the arm's clock now_utime().
std::function<msgs::Reject(const arm_command_t&, std::string*)> command_guard(const CommandGuardConfig& cfg,
                                                                             std::function<std::int64_t()> now_utime);

}  // namespace vgrip::runtime
