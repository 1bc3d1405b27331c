// --envelope-box and --envelope-speed: the cell's motion envelope, for the planner (checks before it
// sends) and the arm side (checks before it executes).
#pragma once

#include <CLI/CLI.hpp>

#include <vector>

#include "vgrip/robot/envelope.hpp"

namespace vgrip::apps {

struct EnvelopeArgs {
  std::vector<double> box;  ///< x0 y0 z0 x1 y1 z1, m in R; empty: the default
  double speed = 0;         ///< m/s; 0: the default
  void add_to(CLI::App* c);
  /// e with what was given applied (validated).
  Envelope apply(Envelope e) const;
};

}  // namespace vgrip::apps
