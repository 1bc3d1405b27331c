// `vgrip demo conveyor`: simulator, tracker and planner grip parts off a moving belt.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_demo_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
