// `vgrip tracker`: the tracker node of a cell — tags in both images, the part's pose by stereo — as a
// process on LCM, or replaying a recorded log.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_tracker_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
