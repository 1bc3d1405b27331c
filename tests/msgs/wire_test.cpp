#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"

using namespace vgrip;
using namespace vgrip::msgs;

namespace {

void identity16(double* m) {
  for (int i = 0; i < 16; ++i) m[i] = (i % 5 == 0) ? 1.0 : 0.0;
}

image_t image(int w, int h, int seq) {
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

stereo_image_t stereo() {
  stereo_image_t s;
  s.utime = 5;
  s.seq = 1;
  to_lcm(make_transform(rotation_from_euler_zyx({0.1, 0.2, 0.3}), Vec3(1.2, 0, 0.8)), s.X_RF);
  s.c1 = image(32, 24, 1);
  s.c2 = image(32, 24, 2);
  return s;
}

arm_status_t arm_status() {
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

arm_command_t arm_command() {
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
  c.auth_size = 32;
  c.auth.assign(32, 0xab);
  return c;
}

features_t features(int n) {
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
  return f;
}

grip_status_t grip_status() {
  grip_status_t g{};
  g.utime = 17;
  g.seq = 6;
  g.phase = grip_status_t::PHASE_TRACK;
  identity16(g.X_RW_pred);
  identity16(g.X_GpGb);
  g.message = "tracking";
  return g;
}

health_t health() {
  health_t h{};
  h.utime = 19;
  h.seq = 7;
  h.node = "planner";
  h.received = 10;
  h.reasons = {"nan", "stale"};
  h.reason_counts = {1, 2};
  h.num_reasons = 2;
  h.last_error = "x";
  return h;
}

sim_truth_t sim_truth() {
  sim_truth_t t{};
  t.utime = 23;
  t.seq = 8;
  identity16(t.X_RF);
  t.num_parts = 2;
  t.part_ids = {4, 5};
  t.X_RW.assign(2, std::vector<double>(16, 0.0));
  for (auto& X : t.X_RW) identity16(X.data());
  return t;
}

step_ack_t step_ack() {
  step_ack_t a{};
  a.utime = 29;
  a.seq = 3;
  a.node = "tracker";
  a.channel = "VGRIP_STEREO";
  a.acked_seq = 41;
  return a;
}

// Every message type: its encoding passes the wire check and decodes back to the same bytes; every
// truncation and every trailing byte is refused without crashing.
template <class T>
void round_trip(const T& m) {
  INFO(T::getTypeName());
  const std::vector<uint8_t> buf = encode(m);
  const WireLimits lim;
  REQUIRE(check_wire<T>(buf.data(), static_cast<int>(buf.size()), lim) == Reject::None);
  T out;
  std::string detail;
  REQUIRE(decode(buf.data(), static_cast<int>(buf.size()), out, lim, &detail) == Reject::None);
  CHECK(encode(out) == buf);
  for (std::size_t cut = 0; cut < buf.size(); cut += std::max<std::size_t>(1, buf.size() / 97))
    CHECK(check_wire<T>(buf.data(), static_cast<int>(cut), lim) == Reject::Truncated);
  std::vector<uint8_t> longer = buf;
  longer.push_back(0);
  CHECK(check_wire<T>(longer.data(), static_cast<int>(longer.size()), lim) == Reject::Trailing);
  std::vector<uint8_t> other = buf;
  other[3] ^= 0x40;
  CHECK(check_wire<T>(other.data(), static_cast<int>(other.size()), lim) == Reject::Fingerprint);
}

void put_i32(std::vector<uint8_t>& b, std::size_t at, int32_t v) {
  const uint32_t u = static_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(u >> (24 - 8 * i));
}

}  // namespace

TEST_CASE("every message type round-trips and survives truncation, trailing bytes and wrong fingerprints", "[msgs]") {
  round_trip(image(16, 8, 1));
  round_trip(stereo());
  round_trip(arm_status());
  round_trip(arm_command());
  round_trip(features(5));
  round_trip(features(0));
  round_trip(grip_status());
  round_trip(health());
  round_trip(sim_truth());
  round_trip(step_ack());
}

TEST_CASE("hostile lengths are refused before anything is allocated", "[msgs]") {
  const WireLimits lim;
  // features_t: fingerprint (8), utime, seq, images_seq (24), then num_features at byte 32.
  std::vector<uint8_t> f = encode(features(3));
  features_t out;
  for (int32_t claim : {-1, -2147483647 - 1}) {
    std::vector<uint8_t> b = f;
    put_i32(b, 32, claim);
    CHECK(decode(b.data(), static_cast<int>(b.size()), out, lim) == Reject::BadLength);
  }
  std::vector<uint8_t> big = f;
  put_i32(big, 32, 100000000);  // LCM's own decoder would allocate gigabytes here
  CHECK(decode(big.data(), static_cast<int>(big.size()), out, lim) == Reject::Oversized);
  std::vector<uint8_t> more = f;
  put_i32(more, 32, 4);  // claims one more feature than the bytes hold
  CHECK(decode(more.data(), static_cast<int>(more.size()), out, lim) == Reject::Truncated);
  // image_t: size field at 8 + 8 + 8 + 4 * 3 + 1 = 37.
  std::vector<uint8_t> im = encode(image(16, 8, 1));
  put_i32(im, 37, 50000000);
  image_t imo;
  CHECK(decode(im.data(), static_cast<int>(im.size()), imo, lim) == Reject::Oversized);
  // health_t: the node string's length at 8 + 16 = 24; zero and negative lengths throw inside LCM 1.3.
  std::vector<uint8_t> h = encode(health());
  health_t ho;
  for (int32_t claim : {0, -5}) {
    std::vector<uint8_t> b = h;
    put_i32(b, 24, claim);
    CHECK(decode(b.data(), static_cast<int>(b.size()), ho, lim) == Reject::BadLength);
  }
  std::vector<uint8_t> nonul = h;
  nonul[24 + 4 + 7] = 'x';  // "planner\0": overwrite the NUL
  CHECK(decode(nonul.data(), static_cast<int>(nonul.size()), ho, lim) == Reject::BadLength);
  // Random bytes never crash and are never accepted as a message.
  std::mt19937 rng(1);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<uint8_t> junk(static_cast<std::size_t>(rng() % 400));
    for (auto& c : junk) c = static_cast<uint8_t>(rng());
    features_t fj;
    CHECK(decode(junk.data(), static_cast<int>(junk.size()), fj, lim) != Reject::None);
  }
}

TEST_CASE("decoded values are validated: NaN, non-rigid transforms, inconsistent images, unknown enums", "[msgs]") {
  const WireLimits lim;
  auto rejected = [&](const auto& m, Reject want) {
    using T = std::decay_t<decltype(m)>;
    const std::vector<uint8_t> b = m.getEncodedSize() > 0 ? [&] {
      std::vector<uint8_t> v(static_cast<std::size_t>(m.getEncodedSize()));
      m.encode(v.data(), 0, static_cast<int>(v.size()));
      return v;
    }() : std::vector<uint8_t>{};
    T out;
    std::string detail;
    const Reject r = decode(b.data(), static_cast<int>(b.size()), out, lim, &detail);
    INFO(detail);
    CHECK(r == want);
    CHECK_FALSE(detail.empty());
  };
  arm_command_t c = arm_command();
  c.X_RG[3] = NAN;
  rejected(c, Reject::NotFinite);
  c = arm_command();
  c.X_RG[0] = 2.0;
  rejected(c, Reject::Invalid);
  c = arm_command();
  c.mode = 9;
  rejected(c, Reject::Invalid);
  c = arm_command();
  c.max_joint_speed_frac = 1.5;
  rejected(c, Reject::Invalid);
  arm_status_t a = arm_status();
  a.q[2] = INFINITY;
  rejected(a, Reject::NotFinite);
  image_t im = image(16, 8, 1);
  im.stride = 20;  // size no longer stride * height
  rejected(im, Reject::Invalid);
  features_t f = features(2);
  f.features[1].p_C1[0] = NAN;
  rejected(f, Reject::NotFinite);
  f = features(2);
  f.quality = 2;
  rejected(f, Reject::Invalid);
  f = features(2);
  f.X_RF[0] = 3;  // the flange pose at exposure must be rigid too: the planner puts the part in R with it
  rejected(f, Reject::Invalid);
  grip_status_t g = grip_status();
  g.phase = 42;
  rejected(g, Reject::Invalid);
}

TEST_CASE("encode refuses messages whose length fields disagree with their vectors", "[msgs]") {
  features_t f = features(3);
  f.num_features = 4;  // LCM 1.3 would read past the vector and overflow the heap
  CHECK_THROWS_WITH(encode(f), Catch::Contains("num_features"));
  arm_command_t c = arm_command();
  c.auth_size = 64;
  CHECK_THROWS_AS(encode(c), std::invalid_argument);
  sim_truth_t t = sim_truth();
  t.X_RW[1].resize(15);
  CHECK_THROWS_AS(encode(t), std::invalid_argument);
  CHECK_NOTHROW(from_lcm(c.X_RG, "X_RG"));
  c.X_RG[1] = 0.5;
  CHECK_THROWS_AS(from_lcm(c.X_RG, "X_RG"), std::invalid_argument);
}
