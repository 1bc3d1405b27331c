// `vgrip calibrate synth|plan|camera|stereo|hand-eye`: synthetic datasets with ground truth, station plans,
// camera and stereo intrinsics (calibrate_camera_command.cpp), and hand-eye calibration of a dataset with
// the closed forms, a refinement (least squares or the chapter's GA) and the held-out check.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_calibrate_command(CLI::App& app, int& exit_code);
/// `camera` and `stereo` under the `calibrate` subcommand.
void add_camera_calibration_commands(CLI::App* calibrate, int& exit_code);

}  // namespace vgrip::apps
