#include "vgrip/stereo/epipolar_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace vgrip {

EpipolarMonitor::EpipolarMonitor(const EpipolarMonitorConfig& cfg) : cfg_(cfg) {
  if (cfg.window == 0) throw std::invalid_argument("epipolar monitor: window must be > 0");
  if (cfg.min_samples > cfg.window) throw std::invalid_argument("epipolar monitor: min_samples > window");
  if (!(cfg.threshold_px > 0)) throw std::invalid_argument("epipolar monitor: threshold_px must be > 0");
  if (!(cfg.max_bad_fraction >= 0 && cfg.max_bad_fraction < 1))
    throw std::invalid_argument("epipolar monitor: max_bad_fraction must be in [0, 1)");
}

void EpipolarMonitor::add(double e) {
  const double v = std::isfinite(e) ? std::abs(e) : INFINITY;
  errors_.push_back(v);
  if (v > cfg_.threshold_px) ++bad_;
  if (errors_.size() > cfg_.window) {
    if (errors_.front() > cfg_.threshold_px) --bad_;
    errors_.pop_front();
  }
}

EpipolarHealth EpipolarMonitor::health() const {
  EpipolarHealth h;
  h.samples = errors_.size();
  h.bad = bad_;
  if (h.samples == 0) return h;
  h.bad_fraction = static_cast<double>(bad_) / static_cast<double>(h.samples);
  std::vector<double> v(errors_.begin(), errors_.end());
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  h.median_error_px = v[v.size() / 2];
  h.recalibration_needed = h.samples >= cfg_.min_samples && h.bad_fraction > cfg_.max_bad_fraction;
  return h;
}

void EpipolarMonitor::reset() {
  errors_.clear();
  bad_ = 0;
}

}  // namespace vgrip
