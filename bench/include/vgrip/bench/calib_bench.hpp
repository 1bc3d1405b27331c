// `vgrip bench calib`: hand-eye accuracy over seeded synthetic trials (median, p95, max per method,
// OpenCV alongside) and time per call next to cv::calibrateHandEye in the same run.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::bench {

struct CalibBenchOptions {
  int trials = 100, stations = 15, ga_trials = 10;
  int checked_trials = 10;  ///< trials that also run calibrate_rig's whole default (the held-out check: slower)
  double min_time_s = 0.2;
  bool progress = true;
  bool intrinsics_only = false;  ///< the camera calibration table alone
};

void run_calib_bench(const CalibBenchOptions& opt);
/// Adds `calib` under the `bench` subcommand.
void add_calib_bench(CLI::App& bench, int& exit_code);

}  // namespace vgrip::bench
