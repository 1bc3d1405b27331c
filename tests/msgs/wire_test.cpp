#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/cell.hpp"
#include "vgrip/msgs/convert.hpp"
#include "../support/sample_messages.hpp"

using namespace vgrip;
using namespace vgrip::msgs;

namespace {

using namespace vgrip::samples;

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
  round_trip(conveyor());
  round_trip(cell());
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
  // Found by fuzzing: a NUL inside a string ("plan\0er"), which LCM decodes whole but encodes only up to
  // the NUL, so the message could not be re-encoded (relayed, logged).
  std::vector<uint8_t> inner = h;
  inner[24 + 4 + 4] = 0;
  CHECK(decode(inner.data(), static_cast<int>(inner.size()), ho, lim) == Reject::BadLength);
  // Found by fuzzing: width * channels overflowed int in the image check (undefined behaviour).
  image_t wide = image(16, 8, 1);
  wide.width = 788553728;
  wide.pixel_format = image_t::PIXEL_RGB8;
  std::vector<uint8_t> wb = encode(wide);
  CHECK(decode(wb.data(), static_cast<int>(wb.size()), imo, lim) == Reject::Invalid);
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
  // The predicted path: a finite step for the points it has, finite points, at most 64 of them.
  g = grip_status();
  g.path_dt_s = 0;
  rejected(g, Reject::Invalid);
  g = grip_status();
  g.path_p_R[1][2] = NAN;
  rejected(g, Reject::NotFinite);
  g = grip_status();
  g.path_p_R.assign(65, {1.0, 0.0, 0.2});
  g.num_path = 65;
  rejected(g, Reject::Oversized);
  g = grip_status();
  g.path_p_R.clear();
  g.num_path = 0;
  g.path_dt_s = NAN;  // no path: its step is not read
  {
    std::vector<uint8_t> b(static_cast<std::size_t>(g.getEncodedSize()));
    g.encode(b.data(), 0, static_cast<int>(b.size()));
    grip_status_t out;
    CHECK(decode(b.data(), static_cast<int>(b.size()), out, lim) == Reject::None);
  }
  // The encoder: a scale of zero or below, a direction that is not a unit vector, NaN.
  for (double cpm : {0.0, -20000.0}) {
    conveyor_t e = conveyor();
    e.counts_per_m = cpm;
    rejected(e, Reject::Invalid);
  }
  conveyor_t e = conveyor();
  e.direction_R[1] = 0.99;
  rejected(e, Reject::Invalid);
  e = conveyor();
  e.direction_R[0] = NAN;
  rejected(e, Reject::NotFinite);
  e = conveyor();
  e.counts_per_m = INFINITY;
  rejected(e, Reject::NotFinite);
  e = conveyor();
  e.position_counts = std::numeric_limits<std::int64_t>::max();  // any count is a count: the stream judges it
  e.direction_R[1] = std::sqrt(0.5), e.direction_R[2] = std::sqrt(0.5);
  // The cell's description: sizes, focal lengths, frames, the belt's direction.
  const auto bad_cell = [&](const std::function<void(cell_t&)>& f, Reject r) {
    cell_t c = cell();
    f(c);
    rejected(c, r);
  };
  bad_cell([](cell_t& c) { c.arm_geometry_m[2] = 0; }, Reject::Invalid);
  bad_cell([](cell_t& c) { c.arm_geometry_m[1] = NAN; }, Reject::NotFinite);
  bad_cell([](cell_t& c) { c.part_size_m[0] = -0.1; }, Reject::Invalid);
  bad_cell([](cell_t& c) { c.width[1] = 0; }, Reject::Invalid);
  bad_cell([](cell_t& c) { c.intrinsics[0][1] = 0; }, Reject::Invalid);
  bad_cell([](cell_t& c) { c.intrinsics[0][3] = INFINITY; }, Reject::NotFinite);
  bad_cell([](cell_t& c) { c.X_FC[1][0] = 2; }, Reject::Invalid);
  bad_cell([](cell_t& c) { c.X_WGa[5] = 0.5; }, Reject::Invalid);
  bad_cell([](cell_t& c) { c.belt_direction_R[1] = 0.9; }, Reject::Invalid);
  bad_cell([](cell_t& c) { c.belt_width_m = 0; }, Reject::Invalid);
  bad_cell([](cell_t& c) { c.symmetry = 0; }, Reject::Invalid);
  bad_cell([](cell_t& c) { c.symmetry = 9; }, Reject::Invalid);
  {
    cell_t c = cell();
    c.has_belt = false;
    c.belt_direction_R[1] = 0;  // no belt: its fields are not read
    c.has_grip = false;
    c.X_WGa[0] = 0;
    std::vector<uint8_t> b(static_cast<std::size_t>(c.getEncodedSize()));
    c.encode(b.data(), 0, static_cast<int>(b.size()));
    cell_t out;
    CHECK(decode(b.data(), static_cast<int>(b.size()), out, lim) == Reject::None);
    const msgs::CellDescription d = msgs::from_lcm(out);
    CHECK_FALSE(d.belt);
    CHECK_FALSE(d.X_WGa);
    CHECK(d.cameras.size() == 2);
    CHECK(d.cameras[1].X_FC.translation().x() == 0.1);
    CHECK(msgs::from_lcm(msgs::to_lcm(d, 1, 2)) == d);
  }
  conveyor_t out;
  std::vector<uint8_t> b(static_cast<std::size_t>(e.getEncodedSize()));
  e.encode(b.data(), 0, static_cast<int>(b.size()));
  CHECK(decode(b.data(), static_cast<int>(b.size()), out, lim) == Reject::None);
  CHECK(out.position_counts == std::numeric_limits<std::int64_t>::max());
}

TEST_CASE("encode refuses messages whose length fields disagree with their vectors", "[msgs]") {
  features_t f = features(3);
  f.num_features = 4;  // LCM 1.3 would read past the vector and overflow the heap
  CHECK_THROWS_WITH(encode(f), Catch::Contains("num_features"));
  arm_command_t c = arm_command();
  health_t h = health();
  h.num_inputs = 3;
  CHECK_THROWS_WITH(encode(h), Catch::Contains("num_inputs"));
  sim_truth_t t = sim_truth();
  t.X_RW[1].resize(15);
  CHECK_THROWS_AS(encode(t), std::invalid_argument);
  CHECK_NOTHROW(from_lcm(c.X_RG, "X_RG"));
  c.X_RG[1] = 0.5;
  CHECK_THROWS_AS(from_lcm(c.X_RG, "X_RG"), std::invalid_argument);
}
