// `vgrip calibrate synth|hand-eye`: synthetic datasets with ground truth, and hand-eye calibration
// of a dataset with a closed-form method and an optional refinement (GA or least squares).
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::apps {

void add_calibrate_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::apps
