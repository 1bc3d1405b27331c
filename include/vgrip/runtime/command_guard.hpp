// The arm side's admission of arm commands (the simulator now, a robot driver later): a command moves
// the arm only if its HMAC tag verifies under the cell's key and its utime lies within a window of the
// arm's own clock; the Inbox then takes only a seq newer than the last accepted one. So a forged,
// replayed, reordered or stale command is counted in health_t and changes nothing.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "vgrip/arm_command_t.hpp"
#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/wire.hpp"

namespace vgrip::runtime {

struct CommandGuardConfig {
  /// The cell's key; none: every well-formed command is taken whatever its tag (--insecure).
  std::optional<msgs::CommandKey> key;
  /// A command's utime must lie within +-window_s of the arm's clock (the planner stamps a command with
  /// the newest arm status or exposure it has seen, so a live command is a few samples behind at most).
  double window_s = 0.25;
};

/// The check for Inbox<arm_command_t>'s Admit, against the arm's clock now_utime().
std::function<msgs::Reject(const arm_command_t&, std::string*)> command_guard(const CommandGuardConfig& cfg,
                                                                             std::function<std::int64_t()> now_utime);

}  // namespace vgrip::runtime
