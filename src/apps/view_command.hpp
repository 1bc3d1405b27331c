// `vgrip view`: the cell in 3D in a browser, live from the bus or from a recorded log (vgrip/view/).
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_view_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
