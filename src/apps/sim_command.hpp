// `vgrip sim`: the simulated cell as an LCM node (stands in for the robot and camera drivers).
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_sim_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
