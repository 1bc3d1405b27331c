#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "vgrip/track/belt_track.hpp"

using namespace vgrip;

namespace {
constexpr double kCpm = 20000;  // counts per metre: 50 um a count
const Vec3 kY(0, 1, 0);

// A belt at 0.5 m/s that steps to 0.8 m/s at 1 s and stops at 2 s: its travel in metres at t.
double belt(double t) {
  if (t < 1) return 0.5 * t;
  if (t < 2) return 0.5 + 0.8 * (t - 1);
  return 1.3;
}
std::int64_t counts(double t, std::int64_t zero = 0) { return zero + static_cast<std::int64_t>(std::floor(belt(t) * kCpm)); }
}  // namespace

TEST_CASE("belt track: travel between encoder samples and just past the newest, through a speed step and a stop", "[track]") {
  BeltTrack b;
  for (int i = 0; i <= 750; ++i) REQUIRE(b.add(i * 0.004, counts(i * 0.004), kCpm, kY) == BeltReject::None);
  CHECK(b.epoch() == 1);
  // Between samples: within a count (quantisation) of the truth, the speed step included.
  double worst = 0;
  for (double t = 1.01; t < 2.99; t += 0.0013) worst = std::max(worst, std::abs(*b.travel(t) - belt(t)));
  CHECK(worst <= 1.0 / kCpm + 1e-12);
  // Stopped since 2 s: the speed is 0 and the travel past the newest sample stays put.
  CHECK(b.speed() == Approx(0).margin(1e-9));
  CHECK(*b.travel(3.05) == Approx(1.3).margin(1.0 / kCpm));
  CHECK_FALSE(b.travel(3.2));  // more than 0.1 s past the newest: not known
  CHECK(b.active(3.05));
  CHECK_FALSE(b.active(3.2));
  CHECK_FALSE(b.travel(0.5));  // older than the 2 s kept
  const Vec3 d = *b.displacement(1.0, 1.5);
  CHECK((d - Vec3(0, 0.4, 0)).norm() < 2.0 / kCpm);
}

TEST_CASE("belt track: the speed measured while running carries the travel past the newest sample", "[track]") {
  BeltTrack b;
  for (int i = 0; i <= 200; ++i) b.add(i * 0.004, counts(i * 0.004), kCpm, kY);  // 0.8 s at 0.5 m/s
  CHECK(b.speed() == Approx(0.5).margin(2.0 / kCpm / 0.02));
  CHECK(*b.travel(0.85) == Approx(0.425).margin(3.0 / kCpm));
}

TEST_CASE("belt track: counts near the top of int64 keep a count's resolution, and a count past it is refused", "[track]") {
  // At 1e6 counts/m and 10 m/s an int64 counter lasts 29,000 years: it wraps nowhere in a plant's life.
  // A counter started just below its top still gives travel to the count, because only differences
  // become doubles; a wrapped count (the top passed, back to the bottom) is a backwards jump.
  const std::int64_t top = std::numeric_limits<std::int64_t>::max();
  const std::int64_t zero = top - counts(2.9);
  BeltTrack b;
  for (int i = 0; i <= 725; ++i) REQUIRE(b.add(i * 0.004, counts(i * 0.004, zero), kCpm, kY) == BeltReject::None);
  CHECK(*b.travel(2.9) == Approx(belt(2.9) - belt(0)).margin(1.0 / kCpm));
  CHECK(*b.travel(1.5) == Approx(belt(1.5)).margin(1.0 / kCpm));
  CHECK(b.add(2.904, std::numeric_limits<std::int64_t>::min(), kCpm, kY) == BeltReject::Backwards);
  CHECK(b.add(2.908, top, kCpm, kY) == BeltReject::None);  // at the top itself: fine
}

TEST_CASE("belt track: counts that run back, jump, change scale or direction, NaN and a zero scale are refused and counted out", "[track]") {
  BeltTrack b;
  REQUIRE(b.add(0.000, 1000, kCpm, kY) == BeltReject::None);
  REQUIRE(b.add(0.004, 1040, kCpm, kY) == BeltReject::None);
  CHECK(b.add(0.008, 1030, kCpm, kY) == BeltReject::None);   // 0.5 mm of backlash: a stopped belt's jitter
  CHECK(b.add(0.012, 1000, kCpm, kY) == BeltReject::Backwards);  // 1.5 mm back
  CHECK(b.add(0.016, 1040 + 4000, kCpm, kY) == BeltReject::Jump);  // 0.2 m in 8 ms: 25 m/s
  CHECK(b.add(0.016, 1050, kCpm, kY) == BeltReject::None);
  CHECK(b.add(0.016, 1060, kCpm, kY) == BeltReject::OutOfOrder);
  CHECK(b.add(0.012, 1060, kCpm, kY) == BeltReject::OutOfOrder);
  CHECK(b.add(0.020, 1060, 2 * kCpm, kY) == BeltReject::ScaleChanged);
  CHECK(b.add(0.020, 1060, kCpm, Vec3(1, 0, 0)) == BeltReject::DirectionChanged);
  CHECK(b.add(0.020, 1060, kCpm, kY) == BeltReject::None);
  CHECK(b.add(0.024, 1070, 0.0, kY) == BeltReject::Invalid);
  CHECK(b.add(0.024, 1070, kCpm, Vec3(0, 0.9, 0)) == BeltReject::Invalid);  // not a unit vector
  CHECK(b.add(NAN, 1070, kCpm, kY) == BeltReject::Invalid);
  CHECK(*b.travel(0.020) == Approx(60 / kCpm));
  CHECK(b.epoch() == 1);
  // Five refusals in a row: the stream restarted (a counter reset); the fifth starts a new epoch.
  BeltTrack r;
  REQUIRE(r.add(0.0, 500000, kCpm, kY) == BeltReject::None);
  for (int i = 1; i <= 4; ++i) CHECK(r.add(0.004 * i, 7, kCpm, kY) == BeltReject::Backwards);
  CHECK(r.epoch() == 1);
  CHECK(r.add(0.020, 7, kCpm, kY) == BeltReject::Backwards);
  CHECK(r.epoch() == 2);
  CHECK(r.add(0.024, 27, kCpm, kY) == BeltReject::None);
  CHECK(*r.travel(0.022) == Approx(10 / kCpm));
  CHECK(r.accepted() == 3);
  CHECK(std::string(to_string(BeltReject::Jump)) == "encoder_jump");
}
