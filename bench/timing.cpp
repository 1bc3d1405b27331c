#include "timing.hpp"

#include <algorithm>
#include <chrono>
#include <vector>

namespace vgrip::bench {

namespace {
volatile double g_sink = 0;
}

double time_per_call_ns(const std::function<double()>& fn, double min_time_s, int repeats) {
  using clock = std::chrono::steady_clock;
  auto run = [&](long n) {
    double acc = 0;
    const auto t0 = clock::now();
    for (long i = 0; i < n; ++i) acc += fn();
    const auto t1 = clock::now();
    g_sink = g_sink + acc;
    return std::chrono::duration<double>(t1 - t0).count();
  };
  long n = 1;
  double t = run(n);
  while (t < min_time_s / 10 && n < (1L << 40)) {  // calibrate on a tenth of the budget
    n *= 4;
    t = run(n);
  }
  const long iters = std::max(1L, static_cast<long>(n * (min_time_s / std::max(t, 1e-9))));
  std::vector<double> per;
  for (int r = 0; r < repeats; ++r) per.push_back(run(iters) / static_cast<double>(iters) * 1e9);
  std::nth_element(per.begin(), per.begin() + per.size() / 2, per.end());
  return per[per.size() / 2];
}

}  // namespace vgrip::bench
