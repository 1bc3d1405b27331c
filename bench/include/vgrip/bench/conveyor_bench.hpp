// `vgrip bench conveyor`: the conveyor demo over belt speeds, both loop equations, with and without the
// predictor (horizon 0) and the belt's encoder, optionally with the belt's speed stepped at every blind
// approach; one table: success rate, grasp error, exposure-to-command compute, real-time factor.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace vgrip::bench {

struct ConveyorBenchOptions {
  std::vector<double> speeds{0.05, 0.1, 0.25, 0.5};
  std::vector<std::string> methods{"15a", "15b"};
  std::vector<std::string> predictor{"on", "off"};
  std::vector<std::string> encoder{"on"};
  std::vector<std::string> plane{"on"};  ///< on: the parts lie flat on the belt (the planner's rest plane); off: full pose
  double belt_step_at_grip = 1.0;
  std::vector<std::string> belt_profile;
  int belt_events = 0;
  double camera_hz = 30;
  int parts = 20;
  double spacing_m = 0;  ///< > 0: parts this far apart on the belt (the period from each speed), not the demo's period
  int attempts = 0;      ///< > 0: each run ends once the planner has gone for this many parts (--parts: the most fed)
  unsigned seed = 1;
  std::string json;  ///< also write the rows here
};

void add_conveyor_bench(CLI::App& bench, int& exit_code);

}  // namespace vgrip::bench
