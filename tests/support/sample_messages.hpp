// Test support: one well-formed sample of every vgrip message type (the wire tests' round trips and the
// fuzzers' seed corpus start from these).
#pragma once

#include <cmath>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"

namespace vgrip::samples {

using msgs::to_lcm;

/// Writes v big-endian at b[at..at+4): a length field of an encoded message, for hostile variants.
inline void put_i32(std::vector<std::uint8_t>& b, std::size_t at, std::int32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(static_cast<std::uint32_t>(v) >> (24 - 8 * i));
}

inline void identity16(double* m) {
  for (int i = 0; i < 16; ++i) m[i] = (i % 5 == 0) ? 1.0 : 0.0;
}

inline image_t image(int w, int h, int seq) {
  image_t im;
  im.utime = 1000 + seq;
  im.seq = seq;
  im.width = w;
  im.height = h;
  im.stride = w;
  im.pixel_format = image_t::PIXEL_MONO8;
  im.size = w * h;
  im.data.assign(static_cast<std::size_t>(im.size), 0);
  for (int i = 0; i < im.size; ++i) im.data[static_cast<std::size_t>(i)] = static_cast<uint8_t>(i * 7);
  return im;
}

inline stereo_image_t stereo() {
  stereo_image_t s;
  s.utime = 5;
  s.seq = 1;
  to_lcm(make_transform(rotation_from_euler_zyx({0.1, 0.2, 0.3}), Vec3(1.2, 0, 0.8)), s.X_RF);
  s.c1 = image(32, 24, 1);
  s.c2 = image(32, 24, 2);
  return s;
}

inline arm_status_t arm_status() {
  arm_status_t a{};
  a.utime = 7;
  a.seq = 3;
  for (int i = 0; i < 6; ++i) a.q[i] = 0.1 * i, a.qd[i] = -0.01 * i;
  identity16(a.X_RF);
  a.gripper_opening_m = 0.05;
  a.mode = arm_command_t::MODE_TRACK;
  a.command_seq = 9;
  return a;
}

inline arm_command_t arm_command() {
  arm_command_t c{};
  c.utime = 11;
  c.seq = 4;
  c.mode = arm_command_t::MODE_LIN;
  c.target_kind = arm_command_t::TARGET_POSE;
  to_lcm(make_transform(rotation_from_euler_zyx({0.0, M_PI, 0.0}), Vec3(1.0, 0.2, 0.3)), c.X_RG);
  c.max_speed_mps = 0.5;
  c.max_angular_speed_rps = 1.0;
  c.max_joint_speed_frac = 0.8;
  c.gripper = arm_command_t::GRIPPER_CLOSE;
  c.features_seq = 17;
  c.features_utime = 10;
  c.horizon_s = 0.08;
  return c;
}

inline features_t features(int n) {
  features_t f{};
  f.utime = 13;
  f.seq = 5;
  f.images_seq = 1;
  for (int i = 0; i < n; ++i) {
    feature_t x{};
    x.id = i;
    x.seen_c1 = x.seen_c2 = true;
    x.px_c1[0] = 100 + i;
    x.p_C1[2] = 0.4;
    x.cov_C1[0] = x.cov_C1[4] = x.cov_C1[8] = 1e-8;
    f.features.push_back(x);
  }
  f.num_features = n;
  f.has_pose = true;
  identity16(f.X_C1W);
  identity16(f.X_RF);
  f.quality = 0.9;
  f.status = features_t::STATUS_OK;
  f.track_id = 2;
  f.num_tracks = 1;
  return f;
}

inline grip_status_t grip_status() {
  grip_status_t g{};
  g.utime = 17;
  g.seq = 6;
  g.phase = grip_status_t::PHASE_TRACK;
  identity16(g.X_RW_pred);
  identity16(g.X_GpGb);
  g.message = "tracking";
  g.path_dt_s = 0.1;
  g.path_p_R = {{1.0, 0.1, 0.2}, {1.0, 0.15, 0.2}};
  g.num_path = 2;
  return g;
}

inline health_t health() {
  health_t h{};
  h.utime = 19;
  h.seq = 7;
  h.node = "planner";
  h.received = 10;
  h.reasons = {"nan", "stale"};
  h.reason_counts = {1, 2};
  h.num_reasons = 2;
  h.drop_channel = {"VGRIP_FEATURES"};
  h.drop_reason = {"held"};
  h.drop_count = {3};
  h.num_drops = 1;
  h.input_channel = {"VGRIP_FEATURES", "VGRIP_ARM_STATUS"};
  h.input_accepted = {40, 250};
  h.input_resyncs = {1, 0};
  h.input_last_utime = {17, 19};
  h.num_inputs = 2;
  h.last_error = "x";
  return h;
}

inline sim_truth_t sim_truth() {
  sim_truth_t t{};
  t.utime = 23;
  t.seq = 8;
  identity16(t.X_RF);
  t.num_parts = 2;
  t.part_ids = {4, 5};
  t.X_RW.assign(2, std::vector<double>(16, 0.0));
  for (auto& X : t.X_RW) identity16(X.data());
  t.num_contacts = 1;
  t.contact_with = {"belt"};
  t.contact_depth_m = {0.002};
  return t;
}

inline conveyor_t conveyor() {
  conveyor_t c{};
  c.utime = 31;
  c.seq = 9;
  c.position_counts = 123456;
  c.counts_per_m = 20000;
  c.direction_R[1] = 1;
  return c;
}

inline cell_t cell() {
  cell_t c{};
  c.utime = 37;
  c.seq = 4;
  const double g[6] = {0.815, 0.35, 0.85, 0.145, 0.82, 0.17};
  std::copy(g, g + 6, c.arm_geometry_m);
  c.num_cameras = 2;
  for (int i = 0; i < 2; ++i) {
    c.width.push_back(640);
    c.height.push_back(480);
    c.intrinsics.push_back({600, 600, 0, 320, 240});
    std::vector<double> X(16);
    identity16(X.data());
    X[3] = 0.1 * i;
    c.X_FC.push_back(X);
  }
  identity16(c.X_FG);
  c.has_grip = true;
  identity16(c.X_WGb);
  identity16(c.X_WGa);
  c.symmetry = 2;
  c.part_size_m[0] = 0.2, c.part_size_m[1] = 0.15, c.part_size_m[2] = 0.1;
  c.has_belt = true;
  c.belt_centre_R[0] = 1.1;
  c.belt_direction_R[1] = 1;
  c.belt_length_m = 3;
  c.belt_width_m = 0.5;
  return c;
}

inline step_ack_t step_ack() {
  step_ack_t a{};
  a.utime = 29;
  a.seq = 3;
  a.node = "tracker";
  a.channel = "VGRIP_STEREO";
  a.acked_seq = 41;
  return a;
}

}  // namespace vgrip::samples
