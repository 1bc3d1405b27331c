// `vgrip arm rsi`: the arm node for a KUKA controller over RSI (the simulator's stand-in for a real arm).
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_arm_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
