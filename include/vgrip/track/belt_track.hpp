// The conveyor's motion from its encoder (industrial line tracking: KUKA.ConveyorTech, ABB conveyor
// tracking): the belt's travel along its direction at any recent time, interpolated between encoder
// samples and carried past the newest on the belt's measured speed for a short while. Vision then only
// has to say where the part sits on the belt; the encoder says how the belt moves, speed changes and
// stops included. Samples that run backwards, jump further than the belt can move, change the scale or
// the direction, or come out of order are refused and counted; a stream that refuses several in a row
// (a counter reset, a replaced encoder) starts again from the last of them, a new reference (epoch()).
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "vgrip/geometry/transform.hpp"

namespace vgrip {

struct BeltTrackConfig {
  double max_speed_mps = 3.0;      ///< a step beyond this speed (plus one count and the jitter) is a jump
  double backlash_m = 0.5e-3;      ///< counts may run back this far (vibration on a stopped belt), no further
  double max_gap_s = 0.1;          ///< no sample for this long: the encoder counts as silent (not active)
  double max_extrapolate_s = 0.1;  ///< travel past the newest sample on its speed for at most this long
  double history_s = 2.0;          ///< samples kept this long (the oldest image measured is younger)
  double speed_window_s = 0.02;    ///< the speed is the travel over (about) this long before the newest sample
  int restart_after = 5;           ///< this many well-formed refusals in a row: the last starts the stream again
};

enum class BeltReject { None, OutOfOrder, Backwards, Jump, ScaleChanged, DirectionChanged, Invalid };
const char* to_string(BeltReject r);

class BeltTrack {
 public:
  explicit BeltTrack(const BeltTrackConfig& cfg = {});
  /// One encoder sample at t (seconds, message time): counts along the unit direction d_R, counts_per_m > 0.
  BeltReject add(double t, std::int64_t counts, double counts_per_m, const Vec3& d_R);
  /// The belt's travel at t, metres from this epoch's first sample, along direction(); nothing before the
  /// history kept, or more than max_extrapolate_s past the newest sample.
  std::optional<double> travel(double t) const;
  /// The belt's motion from t0 to t1 in R (a translation along its direction), when travel() knows both.
  std::optional<Vec3> displacement(double t0, double t1) const;
  Vec3 direction() const { return d_; }
  /// Speed over the last speed_window_s, m/s; 0 with one sample.
  double speed() const;
  /// Samples within max_gap_s of t.
  bool active(double t) const;
  /// Incremented each time the track starts (its first sample, a restart after refusals).
  int epoch() const { return epoch_; }
  std::int64_t accepted() const { return accepted_; }

 private:
  struct Sample {
    double t;
    std::int64_t counts;
  };
  void start(double t, std::int64_t counts, double counts_per_m, const Vec3& d_R);  ///< a new epoch from this sample
  double metres(std::int64_t counts) const;  ///< travel of counts from the reference, exact in int64 first
  BeltTrackConfig cfg_;
  std::deque<Sample> samples_;
  std::int64_t ref_counts_ = 0;
  double counts_per_m_ = 0;
  Vec3 d_ = Vec3::Zero();
  int epoch_ = 0, refused_in_row_ = 0;
  std::int64_t accepted_ = 0;
};

}  // namespace vgrip
