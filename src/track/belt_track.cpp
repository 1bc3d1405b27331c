#include "vgrip/track/belt_track.hpp"

#include <algorithm>
#include <cmath>

namespace vgrip {

const char* to_string(BeltReject r) {
  switch (r) {
    case BeltReject::None: return "none";
    case BeltReject::OutOfOrder: return "encoder_out_of_order";
    case BeltReject::Backwards: return "encoder_backwards";
    case BeltReject::Jump: return "encoder_jump";
    case BeltReject::ScaleChanged: return "encoder_scale_changed";
    case BeltReject::DirectionChanged: return "encoder_direction_changed";
    case BeltReject::Invalid: return "encoder_invalid";
  }
  return "?";
}

BeltTrack::BeltTrack(const BeltTrackConfig& cfg) : cfg_(cfg) {}

double BeltTrack::metres(std::int64_t counts) const {
  // The difference taken modulo 2^64 and read back as signed: exact wherever the true difference fits in
  // an int64 (always: each accepted step is bounded by the jump check), with no signed overflow near the
  // ends of the range. Only the difference becomes a double, so travel keeps a count's resolution at any count.
  const auto d = static_cast<std::int64_t>(static_cast<std::uint64_t>(counts) - static_cast<std::uint64_t>(ref_counts_));
  return static_cast<double>(d) / counts_per_m_;
}

BeltReject BeltTrack::add(double t, std::int64_t counts, double counts_per_m, const Vec3& d_R) {
  if (!std::isfinite(t) || !std::isfinite(counts_per_m) || !(counts_per_m > 0) || !d_R.allFinite() ||
      std::abs(d_R.norm() - 1) > 1e-6) {
    ++refused_in_row_;
    return BeltReject::Invalid;
  }
  // A well-formed sample refused: the restart_after-th in a row starts the stream again from itself (a
  // counter reset, a restarted encoder interface), still reported as what it was against the old one.
  const auto refuse = [&](BeltReject r) {
    if (++refused_in_row_ >= cfg_.restart_after) {
      samples_.clear();
      start(t, counts, counts_per_m, d_R);
    }
    return r;
  };
  if (samples_.empty()) {
    start(t, counts, counts_per_m, d_R);
    return BeltReject::None;
  }
  const Sample& last = samples_.back();
  if (!(t > last.t)) return refuse(BeltReject::OutOfOrder);
  if (std::abs(counts_per_m - counts_per_m_) > 1e-9 * counts_per_m_) return refuse(BeltReject::ScaleChanged);
  if (d_R.dot(d_) < 1 - 1e-9) return refuse(BeltReject::DirectionChanged);
  // The step in counts, as unsigned magnitudes (no signed overflow whatever the two counts are).
  const bool forward = counts >= last.counts;
  const std::uint64_t step = forward ? static_cast<std::uint64_t>(counts) - static_cast<std::uint64_t>(last.counts)
                                     : static_cast<std::uint64_t>(last.counts) - static_cast<std::uint64_t>(counts);
  const double step_m = static_cast<double>(step) / counts_per_m_;
  if (!forward && step_m > cfg_.backlash_m) return refuse(BeltReject::Backwards);
  if (forward && step_m > cfg_.max_speed_mps * (t - last.t) + 1.0 / counts_per_m_ + cfg_.backlash_m) return refuse(BeltReject::Jump);
  refused_in_row_ = 0;
  samples_.push_back({t, counts});
  ++accepted_;
  while (samples_.size() > 2 && samples_.front().t < t - cfg_.history_s) samples_.pop_front();
  return BeltReject::None;
}

void BeltTrack::start(double t, std::int64_t counts, double counts_per_m, const Vec3& d_R) {
  ref_counts_ = counts;
  counts_per_m_ = counts_per_m;
  d_ = d_R;
  ++epoch_;
  refused_in_row_ = 0;
  samples_.push_back({t, counts});
  ++accepted_;
}

double BeltTrack::speed() const {
  if (samples_.size() < 2) return 0;
  const Sample& b = samples_.back();
  auto a = std::upper_bound(samples_.begin(), samples_.end(), b.t - cfg_.speed_window_s,
                            [](double t, const Sample& s) { return t < s.t; });
  if (a != samples_.begin()) --a;
  if (a->t >= b.t) a = samples_.end() - 2;
  return (metres(b.counts) - metres(a->counts)) / (b.t - a->t);
}

std::optional<double> BeltTrack::travel(double t) const {
  if (samples_.empty() || !std::isfinite(t) || t < samples_.front().t) return std::nullopt;
  const Sample& newest = samples_.back();
  if (t >= newest.t) {
    if (t - newest.t > cfg_.max_extrapolate_s) return std::nullopt;
    return metres(newest.counts) + speed() * (t - newest.t);
  }
  const auto hi = std::upper_bound(samples_.begin(), samples_.end(), t, [](double x, const Sample& s) { return x < s.t; });
  const Sample& b = *hi;
  const Sample& a = *std::prev(hi);
  const double s = (t - a.t) / (b.t - a.t);
  return (1 - s) * metres(a.counts) + s * metres(b.counts);
}

std::optional<Vec3> BeltTrack::displacement(double t0, double t1) const {
  const std::optional<double> a = travel(t0), b = travel(t1);
  if (!a || !b) return std::nullopt;
  return (*b - *a) * d_;
}

bool BeltTrack::active(double t) const { return !samples_.empty() && t - samples_.back().t <= cfg_.max_gap_s; }

}  // namespace vgrip
