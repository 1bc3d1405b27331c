#include "vgrip/msgs/wire.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "vgrip/geometry/transform.hpp"
#include "vgrip/msgs/cell.hpp"

namespace vgrip::msgs {

const char* to_string(Reject r) {
  switch (r) {
    case Reject::None: return "none";
    case Reject::Truncated: return "truncated";
    case Reject::Fingerprint: return "fingerprint";
    case Reject::BadLength: return "bad_length";
    case Reject::Oversized: return "oversized";
    case Reject::Trailing: return "trailing_bytes";
    case Reject::NotFinite: return "not_finite";
    case Reject::Invalid: return "invalid";
    case Reject::Duplicate: return "duplicate";
    case Reject::OutOfOrder: return "out_of_order";
    case Reject::Held: return "held";
    case Reject::Stale: return "stale";
    case Reject::Unsigned: return "unsigned";
    case Reject::UnknownKey: return "unknown_key";
    case Reject::Unauthenticated: return "unauthenticated";
    case Reject::Handler: return "handler_error";
  }
  return "?";
}

namespace {

// Walks LCM's big-endian encoding of a known schema without allocating. Field order and sizes mirror
// lcm_types/*.lcm; tests check the walk consumes exactly what the generated encoder writes.
class Walker {
 public:
  Walker(const void* buf, int len, const WireLimits& lim)
      : p_(static_cast<const std::uint8_t*>(buf)), len_(len), lim_(lim) {}
  Reject error() const { return err_; }
  bool ok() const { return err_ == Reject::None; }
  int pos() const { return pos_; }
  const WireLimits& limits() const { return lim_; }

  void skip(long n) {
    if (!ok()) return;
    if (n < 0 || n > len_ - pos_) {
      err_ = Reject::Truncated;
      return;
    }
    pos_ += static_cast<int>(n);
  }
  std::int64_t i64() {
    std::int64_t v = 0;
    if (need(8))
      for (int i = 0; i < 8; ++i) v = static_cast<std::int64_t>((static_cast<std::uint64_t>(v) << 8) | p_[pos_++]);
    return v;
  }
  std::int32_t i32() {
    std::uint32_t v = 0;
    if (need(4))
      for (int i = 0; i < 4; ++i) v = (v << 8) | p_[pos_++];
    return static_cast<std::int32_t>(v);
  }
  /// A length field: >= 0 and <= cap, else flagged.
  int length(int cap) {
    const std::int32_t n = i32();
    if (!ok()) return 0;
    if (n < 0) return fail(Reject::BadLength), 0;
    if (n > cap) return fail(Reject::Oversized), 0;
    return n;
  }
  void string() {
    const std::int32_t n = i32();
    if (!ok()) return;
    if (n <= 0) return fail(Reject::BadLength);
    if (n > lim_.max_string) return fail(Reject::Oversized);
    if (n > len_ - pos_) return fail(Reject::Truncated);
    if (p_[pos_ + n - 1] != 0) return fail(Reject::BadLength);
    // A NUL inside: LCM would decode the whole length but encode only up to the NUL (found by fuzzing).
    if (std::memchr(p_ + pos_, 0, static_cast<std::size_t>(n - 1)) != nullptr) return fail(Reject::BadLength);
    pos_ += n;
  }
  void fingerprint(std::int64_t hash) {
    if (i64() != hash && ok()) fail(Reject::Fingerprint);
  }
  void fail(Reject r) {
    if (ok()) err_ = r;
  }
  Reject finish() {
    if (ok() && pos_ != len_) err_ = Reject::Trailing;
    return err_;
  }

 private:
  bool need(int n) {
    if (!ok()) return false;
    if (n > len_ - pos_) {
      err_ = Reject::Truncated;
      return false;
    }
    return true;
  }
  const std::uint8_t* p_;
  int len_, pos_ = 0;
  const WireLimits& lim_;
  Reject err_ = Reject::None;
};

constexpr long kI64 = 8, kI32 = 4, kI8 = 1, kD = 8;

void walk_image(Walker& w) {  // utime seq width height stride pixel_format size data[size]
  w.skip(2 * kI64 + 3 * kI32 + kI8);
  w.skip(w.length(w.limits().max_image_bytes));
}

void walk_feature(Walker& w) {  // id seen_c1 seen_c2 px_c1[2] px_c2[2] p_C1[3] cov_C1[9] epipolar_err_px
  w.skip(kI32 + 2 * kI8 + (2 + 2 + 3 + 9 + 1) * kD);
}

bool finite(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

// A 3-vector of length 1 (to 1e-6): a direction.
bool unit3(const double* v) { return std::abs(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) - 1) <= 1e-6; }

// A row-major rigid transform: finite, last row 0 0 0 1, orthonormal rotation.
bool rigid(const double* m) {
  if (!finite(m, 16)) return false;
  if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1) return false;
  Mat3 R;
  R << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  return is_rotation(R, 1e-6);
}

std::string bad(Reject* why, Reject r, const std::string& what) {
  *why = r;
  return what;
}

}  // namespace

template <>
Reject check_wire<image_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(image_t::getHash());
  walk_image(w);
  return w.finish();
}

template <>
Reject check_wire<stereo_image_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(stereo_image_t::getHash());
  w.skip(2 * kI64 + 16 * kD);
  walk_image(w);
  walk_image(w);
  return w.finish();
}

template <>
Reject check_wire<arm_status_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(arm_status_t::getHash());
  w.skip(2 * kI64 + (6 + 6 + 16 + 1) * kD + 3 * kI8 + kI64);
  return w.finish();
}

template <>
Reject check_wire<arm_command_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(arm_command_t::getHash());
  w.skip(2 * kI64 + 2 * kI8 + (16 + 6 + 3 + 6) * kD + kI8 + 2 * kI64 + kD);
  return w.finish();
}

template <>
Reject check_wire<features_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(features_t::getHash());
  w.skip(3 * kI64);
  const int n = w.length(lim.max_features);
  for (int i = 0; i < n && w.ok(); ++i) walk_feature(w);
  w.skip(kI8 + (16 + 36 + 16 + 2) * kD + kI8 + 2 * kI32);
  return w.finish();
}

template <>
Reject check_wire<grip_status_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(grip_status_t::getHash());
  w.skip(2 * kI64 + kI8 + (16 + 16 + 2) * kD + kI64 + kD);
  w.string();
  const int n = w.length(kMaxGripPath);
  w.skip(kD + n * 3 * kD);
  return w.finish();
}

template <>
Reject check_wire<health_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(health_t::getHash());
  w.skip(2 * kI64);
  w.string();
  w.skip(3 * kI64);
  const int n = w.length(lim.max_reasons);
  for (int i = 0; i < n && w.ok(); ++i) w.string();
  w.skip(n * kI64);
  const int d = w.length(lim.max_reasons);
  for (int i = 0; i < 2 * d && w.ok(); ++i) w.string();
  w.skip(d * kI64);
  const int in = w.length(lim.max_reasons);
  for (int i = 0; i < in && w.ok(); ++i) w.string();
  w.skip(3 * in * kI64);
  w.string();
  return w.finish();
}

template <>
Reject check_wire<step_ack_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(step_ack_t::getHash());
  w.skip(2 * kI64);
  w.string();
  w.string();
  w.skip(kI64);
  return w.finish();
}

template <>
Reject check_wire<conveyor_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(conveyor_t::getHash());
  w.skip(3 * kI64 + 4 * kD);
  return w.finish();
}

template <>
Reject check_wire<cell_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(cell_t::getHash());
  w.skip(2 * kI64 + 6 * kD);
  const int n = w.length(kMaxCellCameras);
  w.skip(n * 2 * kI32 + n * (5 + 16) * kD);
  w.skip(16 * kD + kI8 + 32 * kD + kI8 + 3 * kD + kI8 + 8 * kD);
  return w.finish();
}

template <>
Reject check_wire<sim_truth_t>(const void* buf, int len, const WireLimits& lim) {
  Walker w(buf, len, lim);
  w.fingerprint(sim_truth_t::getHash());
  w.skip(2 * kI64 + 16 * kD);
  const int n = w.length(lim.max_parts);
  w.skip(n * kI32 + n * 16 * kD);
  const int c = w.length(lim.max_parts);
  for (int i = 0; i < c && w.ok(); ++i) w.string();
  w.skip(c * kD);
  return w.finish();
}

std::string validate(const image_t& m, Reject* why) {
  if (m.width <= 0 || m.height <= 0) return bad(why, Reject::Invalid, "image size must be positive");
  const int channels = m.pixel_format == image_t::PIXEL_MONO8 ? 1 : m.pixel_format == image_t::PIXEL_RGB8 ? 3 : 0;
  if (channels == 0) return bad(why, Reject::Invalid, "unknown pixel_format " + std::to_string(m.pixel_format));
  if (m.stride < static_cast<long>(m.width) * channels) return bad(why, Reject::Invalid, "stride shorter than a row");
  if (static_cast<long>(m.stride) * m.height != m.size) return bad(why, Reject::Invalid, "size != stride * height");
  return "";
}

std::string validate(const stereo_image_t& m, Reject* why) {
  if (!rigid(m.X_RF)) return bad(why, finite(m.X_RF, 16) ? Reject::Invalid : Reject::NotFinite, "X_RF is not rigid");
  std::string e = validate(m.c1, why);
  if (!e.empty()) return "c1: " + e;
  e = validate(m.c2, why);
  if (!e.empty()) return "c2: " + e;
  return "";
}

std::string validate(const arm_status_t& m, Reject* why) {
  if (!finite(m.q, 6) || !finite(m.qd, 6) || !std::isfinite(m.gripper_opening_m))
    return bad(why, Reject::NotFinite, "joint state is not finite");
  if (!rigid(m.X_RF)) return bad(why, finite(m.X_RF, 16) ? Reject::Invalid : Reject::NotFinite, "X_RF is not rigid");
  if (m.mode < arm_command_t::MODE_HOLD || m.mode > arm_command_t::MODE_TRACK)
    return bad(why, Reject::Invalid, "unknown mode " + std::to_string(m.mode));
  return "";
}

std::string validate(const conveyor_t& m, Reject* why) {
  if (!std::isfinite(m.counts_per_m) || !finite(m.direction_R, 3)) return bad(why, Reject::NotFinite, "counts_per_m or direction_R is not finite");
  if (!(m.counts_per_m > 0)) return bad(why, Reject::Invalid, "counts_per_m must be positive");
  if (!unit3(m.direction_R)) return bad(why, Reject::Invalid, "direction_R is not a unit vector");
  return "";
}

std::string validate(const arm_command_t& m, Reject* why) {
  if (m.mode < arm_command_t::MODE_HOLD || m.mode > arm_command_t::MODE_TRACK)
    return bad(why, Reject::Invalid, "unknown mode " + std::to_string(m.mode));
  if (m.target_kind != arm_command_t::TARGET_POSE && m.target_kind != arm_command_t::TARGET_JOINTS)
    return bad(why, Reject::Invalid, "unknown target_kind " + std::to_string(m.target_kind));
  if (m.gripper < arm_command_t::GRIPPER_KEEP || m.gripper > arm_command_t::GRIPPER_CLOSE)
    return bad(why, Reject::Invalid, "unknown gripper command " + std::to_string(m.gripper));
  const double lim[] = {m.max_speed_mps, m.max_angular_speed_rps, m.max_joint_speed_frac, m.horizon_s};
  if (!finite(lim, 4) || !finite(m.q, 6) || !finite(m.target_twist, 6))
    return bad(why, Reject::NotFinite, "a limit, joint target or target twist is not finite");
  if (m.max_speed_mps < 0 || m.max_angular_speed_rps < 0 || m.max_joint_speed_frac < 0 || m.max_joint_speed_frac > 1)
    return bad(why, Reject::Invalid, "speed limits out of range");
  if (m.target_kind == arm_command_t::TARGET_POSE && m.mode >= arm_command_t::MODE_PTP && !rigid(m.X_RG))
    return bad(why, finite(m.X_RG, 16) ? Reject::Invalid : Reject::NotFinite, "X_RG is not rigid");
  return "";
}

std::string validate(const features_t& m, Reject* why) {
  for (const feature_t& f : m.features) {
    if ((f.seen_c1 && !finite(f.px_c1, 2)) || (f.seen_c2 && !finite(f.px_c2, 2)) || !finite(f.p_C1, 3) ||
        !finite(f.cov_C1, 9))
      return bad(why, Reject::NotFinite, "feature " + std::to_string(f.id) + " is not finite");
  }
  if (m.has_pose && !rigid(m.X_C1W))
    return bad(why, finite(m.X_C1W, 16) ? Reject::Invalid : Reject::NotFinite, "X_C1W is not rigid");
  if (!rigid(m.X_RF)) return bad(why, finite(m.X_RF, 16) ? Reject::Invalid : Reject::NotFinite, "X_RF is not rigid");
  if (m.has_pose && !finite(m.cov_X_C1W, 36)) return bad(why, Reject::NotFinite, "pose covariance is not finite");
  if (!std::isfinite(m.quality) || m.quality < 0 || m.quality > 1) return bad(why, Reject::Invalid, "quality outside [0, 1]");
  if (m.status < features_t::STATUS_OK || m.status > features_t::STATUS_NO_OBJECT)
    return bad(why, Reject::Invalid, "unknown status " + std::to_string(m.status));
  if (m.track_id < 0 || m.num_tracks < 0 || (m.track_id > 0 && (m.num_tracks < 1 || !m.has_pose)))
    return bad(why, Reject::Invalid, "track " + std::to_string(m.track_id) + " of " + std::to_string(m.num_tracks) + " (a track has a pose)");
  return "";
}

std::string validate(const grip_status_t& m, Reject* why) {
  if (!finite(m.X_RW_pred, 16) || !finite(m.X_GpGb, 16) || !std::isfinite(m.pos_err_m) || !std::isfinite(m.rot_err_rad))
    return bad(why, Reject::NotFinite, "grip status is not finite");
  const bool known = m.phase == grip_status_t::PHASE_SEARCH || m.phase == grip_status_t::PHASE_TRACK ||
                     m.phase == grip_status_t::PHASE_GRIP || m.phase == grip_status_t::PHASE_LIFT ||
                     m.phase == grip_status_t::PHASE_PLACE || m.phase == grip_status_t::PHASE_HOLD;
  if (!known)
    return bad(why, Reject::Invalid, "unknown phase " + std::to_string(m.phase));
  if (m.num_path < 0 || m.num_path > kMaxGripPath) return bad(why, Reject::Invalid, "num_path outside 0..64");
  if (m.num_path > 0 && !(std::isfinite(m.path_dt_s) && m.path_dt_s > 0 && m.path_dt_s <= 10))
    return bad(why, Reject::Invalid, "path_dt_s outside (0, 10] s");
  for (const auto& p : m.path_p_R)
    if (p.size() != 3 || !finite(p.data(), 3)) return bad(why, Reject::NotFinite, "the predicted path is not finite");
  return "";
}

std::string validate(const health_t& m, Reject* why) {
  if (m.received < 0 || m.rejected < 0 || m.late < 0) return bad(why, Reject::Invalid, "negative counters");
  return "";
}

std::string validate(const step_ack_t& m, Reject* why) {
  if (m.node.empty() || m.channel.empty()) return bad(why, Reject::Invalid, "no node or channel named");
  return "";
}

std::string validate(const cell_t& m, Reject* why) {
  if (!finite(m.arm_geometry_m, 6) || !finite(m.part_size_m, 3) || !finite(m.belt_centre_R, 3) || !finite(m.belt_direction_R, 3) ||
      !std::isfinite(m.belt_length_m) || !std::isfinite(m.belt_width_m))
    return bad(why, Reject::NotFinite, "a dimension is not finite");
  for (int i = 0; i < 6; ++i)
    if (m.arm_geometry_m[i] < 0 || m.arm_geometry_m[i] > 10) return bad(why, Reject::Invalid, "an arm dimension is outside 0..10 m");
  if (!(m.arm_geometry_m[0] > 0 && m.arm_geometry_m[2] > 0 && m.arm_geometry_m[4] > 0))
    return bad(why, Reject::Invalid, "the arm's d1, a2 and d4 must be positive");
  for (int i = 0; i < 3; ++i)
    if (!(m.part_size_m[i] > 0 && m.part_size_m[i] < 10)) return bad(why, Reject::Invalid, "the part's size must be in (0, 10) m");
  if (m.num_cameras < 0 || m.num_cameras > kMaxCellCameras) return bad(why, Reject::Invalid, "num_cameras outside 0..8");
  for (int i = 0; i < m.num_cameras; ++i) {
    if (m.width[i] <= 0 || m.height[i] <= 0) return bad(why, Reject::Invalid, "a camera's size must be positive");
    if (!finite(m.intrinsics[i].data(), 5)) return bad(why, Reject::NotFinite, "a camera's intrinsics are not finite");
    if (!(m.intrinsics[i][0] > 0 && m.intrinsics[i][1] > 0)) return bad(why, Reject::Invalid, "a camera's focal length must be positive");
    if (!rigid(m.X_FC[i].data())) return bad(why, Reject::Invalid, "X_FC is not rigid");
  }
  if (!rigid(m.X_FG)) return bad(why, Reject::Invalid, "X_FG is not rigid");
  if (m.has_grip && (!rigid(m.X_WGb) || !rigid(m.X_WGa))) return bad(why, Reject::Invalid, "X_WGb or X_WGa is not rigid");
  if (m.symmetry < 1 || m.symmetry > 8) return bad(why, Reject::Invalid, "symmetry outside 1..8");
  if (m.has_belt) {
    if (!unit3(m.belt_direction_R)) return bad(why, Reject::Invalid, "belt_direction_R is not a unit vector");
    if (!(m.belt_length_m > 0 && m.belt_width_m > 0)) return bad(why, Reject::Invalid, "the belt's size must be positive");
  }
  return "";
}

std::string validate(const sim_truth_t& m, Reject* why) {
  if (!rigid(m.X_RF)) return bad(why, Reject::Invalid, "X_RF is not rigid");
  for (const auto& X : m.X_RW)
    if (!rigid(X.data())) return bad(why, Reject::Invalid, "a part pose is not rigid");
  if (!finite(m.contact_depth_m.data(), static_cast<int>(m.contact_depth_m.size())))
    return bad(why, Reject::NotFinite, "a contact depth is not finite");
  return "";
}

}  // namespace vgrip::msgs
