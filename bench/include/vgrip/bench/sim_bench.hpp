// `vgrip bench sim`: real-time factor of the headless simulated cell (1 kHz physics, arm tracking the
// belt, stereo rendering at the camera rate), time per physics step and per stereo render.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::bench {

struct SimBenchOptions {
  double seconds = 5.0, camera_hz = 30.0;
  int parts = 3;
  bool progress = true;
};

void run_sim_bench(const SimBenchOptions& opt);
void add_sim_bench(CLI::App& bench, int& exit_code);

}  // namespace vgrip::bench
