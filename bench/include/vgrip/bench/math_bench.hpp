// `vgrip bench math`: time per call of the math core next to the OpenCV (or Eigen) routine doing
// the same work, measured in the same run, printed as a table or JSON rows.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace vgrip::bench {

struct BenchRow {
  std::string name;
  double ns_per_call = 0;
  std::string peer;
  double peer_ns_per_call = 0;
};

struct MathBenchOptions {
  double min_time_s = 0.2;  ///< per measurement (each is repeated 5 times, the median kept)
  bool progress = true;     ///< progress lines on stderr
};

std::vector<BenchRow> run_math_bench(const MathBenchOptions& opt);

/// Adds `bench math [--json] [--min-time S]` to app.
void add_bench_command(CLI::App& app, int& exit_code);

}  // namespace vgrip::bench
