// The plots' numbers over a whole log, kept per 0.1 s of log time (an hour is 36,000 samples, about 0.6 MB),
// so a page that seeks or opens mid-log gets the plots of the half minute before the play head at once,
// the same however it got there, instead of plots that start empty at every seek.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vgrip/view/scene.hpp"

namespace vgrip::view {

class PlotHistory {
 public:
  explicit PlotHistory(double dt_s = 0.1);
  /// The scene's sample at log time t_s (seconds from the log's start; not before the last one added):
  /// the last of each bucket of dt_s is kept. A latency is kept once per measurement.
  void add(double t_s, const PlotSample& s);
  /// {"type":"history","t":t_s,"window_s":w,"tracked":[[t,v]...],"predicted":...,"target":...,"latency":...}
  /// of the buckets in [t_s - window_s, t_s].
  std::string json(double t_s, double window_s = 30) const;
  std::size_t buckets() const { return v_.size(); }

 private:
  double dt_;
  std::vector<std::array<float, 4>> v_;  // tracked, predicted, target (mm), latency (ms); NaN: none
  std::int64_t last_latency_seq_ = -1;
};

}  // namespace vgrip::view
