// `vgrip bench lcm`: latency (median, 99th percentile) and throughput of features_t and a 2 x 640x480
// stereo_image_t, over memq in one process or round trip over UDP multicast; and a camera's stream of
// stereo pairs between two processes over UDP multicast (round trips, pairs lost).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace vgrip::bench {

struct LcmBenchOptions {
  std::string url = "memq://";
  int count = 2000;
  /// > 0: only the stream of stereo pairs between two processes over the udpm url, this long, at stream_hz.
  double stream_s = 0, stream_hz = 60;
  bool progress = true;
};

void run_lcm_bench(const LcmBenchOptions& opt);
void add_lcm_bench(CLI::App& bench, int& exit_code);

}  // namespace vgrip::bench
