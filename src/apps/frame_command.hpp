// `vgrip frame`: a robot engineer's converter between KUKA frames, 4x4 matrices and quaternions.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

/// Adds the `frame` subcommand to app; it runs from the callback and sets exit_code.
void add_frame_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
