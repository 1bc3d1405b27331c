#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/track/pose_filter.hpp"

using namespace vgrip;

namespace {
// A part on a belt at 0.5 m/s along y that also turns slowly about the vertical (pushed by a guide).
Transform truth(double t) {
  Transform X = Transform::Identity();
  X.linear() = rotation_from_euler_zyx({0.3 * t, 0.02, -0.01});
  X.translation() = Vec3(1.2, -0.5 + 0.5 * t, 0.48);
  return X;
}

PoseFilterConfig belt_config() {
  PoseFilterConfig c;
  c.position.process_sigma = 0.005;
  c.position.measurement_sigma = 0.3e-3;
  c.rotation_sigma = 2e-3;
  c.angular_process_sigma = 0.01;
  return c;
}

Transform noisy(const Transform& X, std::mt19937& rng, double sp, double sr) {
  std::normal_distribution<double> n(0.0, 1.0);
  Transform Y = X;
  Y.translation() += sp * Vec3(n(rng), n(rng), n(rng));
  Y.linear() = rotation_exp(sr * Vec3(n(rng), n(rng), n(rng))) * X.linear();
  return Y;
}
}  // namespace

TEST_CASE("pose predictor: 100 ms ahead of a 0.5 m/s turning part, <= 0.5 mm and 0.1 deg RMS", "[track]") {
  PoseFilter f(belt_config());
  std::mt19937 rng(3);
  double ssp = 0, ssr = 0;
  int n = 0;
  for (double t = 0; t < 4.0; t += 1.0 / 30) {
    REQUIRE(f.update(t, noisy(truth(t), rng, 0.3e-3, 2e-3)) == UpdateResult::Accepted);
    if (t < 1.0) continue;
    const Transform X = *f.predict(t + 0.1), Xt = truth(t + 0.1);
    ssp += (X.translation() - Xt.translation()).squaredNorm();
    ssr += std::pow(rotation_distance(X.linear(), Xt.linear()), 2);
    ++n;
  }
  const double rms_mm = std::sqrt(ssp / n) * 1e3, rms_deg = std::sqrt(ssr / n) * 180 / M_PI;
  INFO("RMS " << rms_mm << " mm, " << rms_deg << " deg");
  CHECK(rms_mm <= 0.5);
  CHECK(rms_deg <= 0.1);
  const Vec6 v = *f.velocity();
  CHECK((v.head<3>() - Vec3(0, 0.5, 0)).norm() < 0.01);
  CHECK(std::abs(v[5] - 0.3) < 0.02);  // the turn about z, in R (B and C are small)
}

TEST_CASE("pose predictor: a wrong pose is rejected whole, a lasting change is followed", "[track]") {
  PoseFilter f(belt_config());
  std::mt19937 rng(4);
  double t = 0;
  for (; t < 1.0; t += 1.0 / 30) f.update(t, noisy(truth(t), rng, 0.3e-3, 2e-3));
  // Position right, orientation flipped by 20 deg (a mis-assigned tag): gated, the state stays.
  Transform bad = truth(t);
  bad.linear() = rotation_exp(Vec3(0, 0, 0.35)) * bad.linear();
  CHECK(f.update(t, bad) == UpdateResult::Gated);
  CHECK(rotation_distance(f.predict(t)->linear(), truth(t).linear()) < 0.01);
  // The part is knocked 5 cm sideways and stays there: after max_gated tries the filter follows.
  const auto moved = [](double s) {
    Transform X = truth(s);
    X.translation().x() += 0.05;
    return X;
  };
  UpdateResult r = UpdateResult::Gated;
  int tries = 0;
  for (; r == UpdateResult::Gated && tries < 10; ++tries, t += 1.0 / 30) r = f.update(t, moved(t));
  CHECK(r == UpdateResult::Accepted);
  CHECK(tries == belt_config().position.max_gated - 1);  // the wrong orientation just before was the first in the row
  for (int i = 0; i < 30; ++i, t += 1.0 / 30) f.update(t, noisy(moved(t), rng, 0.3e-3, 2e-3));
  CHECK((f.predict(t)->translation() - moved(t).translation()).norm() < 2e-3);
}

TEST_CASE("pose predictor: covariance grows without measurements, silence drops the track, bad input", "[track]") {
  PoseFilter f(belt_config());
  std::mt19937 rng(5);
  CHECK_FALSE(f.predict(0.0));
  double t = 0;
  for (; t < 1.0; t += 1.0 / 30) f.update(t, noisy(truth(t), rng, 0.3e-3, 2e-3));
  Mat6 c0, c1;
  f.predict(t, &c0);
  f.predict(t + 0.3, &c1);
  CHECK(c1.trace() > c0.trace());
  CHECK(c1(3, 3) > c0(3, 3));
  CHECK(f.update(t - 0.5, truth(t - 0.5)) == UpdateResult::OutOfOrder);
  Transform nan = truth(t);
  nan(0, 3) = NAN;
  CHECK(f.update(t, nan) == UpdateResult::Invalid);
  CHECK(f.active(t + 0.4));
  CHECK_FALSE(f.active(t + 0.6));  // max_silence_s = 0.5
  CHECK(f.update(t + 1.0, truth(t + 1.0)) == UpdateResult::Dropped);  // a new track
  CHECK(f.velocity()->head<3>().norm() == 0.0);
}
