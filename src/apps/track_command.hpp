// `vgrip track`: offline tracking of a recorded image sequence (a ViSP user's .cao model, .pos pose and
// camera XML, or AprilTags), writing the poses per frame, a report and pictures with the model drawn.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_track_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
