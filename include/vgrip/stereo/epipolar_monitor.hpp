// Epipolar health monitor (section 2.3.1): over a rolling window of matches, the fraction whose
// epipolar error exceeds a threshold; above a set rate the rig is flagged for recalibration.
#pragma once

#include <cstddef>
#include <deque>

namespace vgrip {

struct EpipolarMonitorConfig {
  std::size_t window = 500;        ///< matches kept
  std::size_t min_samples = 100;   ///< no verdict before this many
  double threshold_px = 1.0;       ///< a match above this epipolar error counts as bad
  double max_bad_fraction = 0.2;   ///< recalibration flagged above this fraction
};

struct EpipolarHealth {
  std::size_t samples = 0;
  std::size_t bad = 0;
  double bad_fraction = 0;
  double median_error_px = 0;
  bool recalibration_needed = false;
};

class EpipolarMonitor {
 public:
  /// Throws std::invalid_argument on an empty window, min_samples > window, or bad threshold/rate.
  explicit EpipolarMonitor(const EpipolarMonitorConfig& cfg = {});
  /// Adds one match's epipolar error (pixels). Non-finite errors count as bad.
  void add(double error_px);
  EpipolarHealth health() const;
  void reset();

 private:
  EpipolarMonitorConfig cfg_;
  std::deque<double> errors_;
  std::size_t bad_ = 0;
};

}  // namespace vgrip
