// `vgrip bench rsi`: the RSI arm node's answer latency (datagram in to answer out, as the node measures
// it) and the controller's round trip (send to answer in), at the RSI cycle against the clock over UDP on
// 127.0.0.1, idle and with every core kept busy by spinning processes, each next to a bare answerer
// measured the same way in the same run (it only echoes the IPOC: the floor the kernel and the scheduler
// set); and the driver's own time per datagram while holding, in a PTP and in TRACK.
#pragma once

#include <CLI/CLI.hpp>

namespace vgrip::bench {

struct RsiBenchOptions {
  double seconds = 3.0;   ///< per phase
  double cycle_ms = 4.0;
  int spinners = 0;       ///< busy processes in the loaded phases (0: one per core)
  int rt_priority = 0;    ///< > 0: the answering thread runs SCHED_FIFO at this priority, where allowed
  bool progress = true;
};

int run_rsi_bench(const RsiBenchOptions& opt);
void add_rsi_bench(CLI::App& bench, int& exit_code);

}  // namespace vgrip::bench
