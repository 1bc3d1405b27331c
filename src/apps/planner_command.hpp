// `vgrip planner`: the planner node of a real cell — teach its grip from live traffic, then run it.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_planner_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
