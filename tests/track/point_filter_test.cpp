#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "vgrip/track/point_filter.hpp"

using namespace vgrip;

namespace {
// RMS error of the prediction `ahead` seconds past each measurement of a trajectory sampled at `rate` Hz.
template <class Traj>
double prediction_rms(PointFilter& f, const Traj& traj, double rate, double ahead, double noise, unsigned seed,
                      double seconds = 4.0, double settle = 1.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  double ss = 0;
  int count = 0;
  for (double t = 0; t < seconds; t += 1.0 / rate) {
    f.update(t, traj(t) + Vec3(n(rng), n(rng), n(rng)));
    if (t < settle) continue;
    ss += (*f.predict(t + ahead) - traj(t + ahead)).squaredNorm();
    ++count;
  }
  return std::sqrt(ss / count);
}
}  // namespace

TEST_CASE("constant velocity: 100 ms ahead of a 0.5 m/s part with 0.3 mm noise, <= 0.5 mm RMS", "[track]") {
  PointFilterConfig cfg;
  cfg.process_sigma = 0.005;  // a belt runs steadily: little process noise, long memory
  PointFilter f(cfg);
  const auto line = [](double t) { return Vec3(1.2 + 0.5 * t, 0.3, 0.45); };
  const double rms = prediction_rms(f, line, 30.0, 0.1, 0.3e-3, 1);
  INFO("RMS " << rms * 1e3 << " mm");
  CHECK(rms <= 0.5e-3);
  CHECK((*f.velocity() - Vec3(0.5, 0, 0)).norm() < 0.01);
}

TEST_CASE("constant acceleration follows speed changes and curves better than constant velocity", "[track]") {
  const auto curve = [](double t) { return Vec3(0.3 * std::cos(0.8 * t), 0.3 * std::sin(0.8 * t), 0.45); };
  PointFilterConfig cv;
  cv.process_sigma = 0.2;
  PointFilterConfig ca = cv;
  ca.model = MotionModel::ConstantAcceleration;
  ca.process_sigma = 0.3;
  PointFilter fcv(cv), fca(ca);
  const double e_cv = prediction_rms(fcv, curve, 30.0, 0.1, 0.3e-3, 2);
  const double e_ca = prediction_rms(fca, curve, 30.0, 0.1, 0.3e-3, 2);
  INFO("curve: CV " << e_cv * 1e3 << " mm, CA " << e_ca * 1e3 << " mm");
  CHECK(e_ca < 0.7 * e_cv);
  CHECK(e_ca < 1.5e-3);
  // A belt that speeds up from 0.2 to 0.5 m/s over 0.5 s: constant acceleration keeps up.
  const auto ramp = [](double t) {
    const double t0 = 2.0, t1 = 2.5;
    const double x = t < t0 ? 0.2 * t : t < t1 ? 0.2 * t0 + 0.2 * (t - t0) + 0.3 * (t - t0) * (t - t0) : 0.2 * t0 + 0.2 * (t1 - t0) + 0.3 * 0.25 + 0.5 * (t - t1);
    return Vec3(x, 0.0, 0.45);
  };
  PointFilter rcv(cv), rca(ca);
  const double r_cv = prediction_rms(rcv, ramp, 30.0, 0.1, 0.3e-3, 3);
  const double r_ca = prediction_rms(rca, ramp, 30.0, 0.1, 0.3e-3, 3);
  INFO("speed ramp: CV " << r_cv * 1e3 << " mm, CA " << r_ca * 1e3 << " mm");
  CHECK(r_ca < r_cv);
}

TEST_CASE("outliers are gated, gaps grow the covariance, silence drops the track, bad input is refused", "[track]") {
  PointFilter f;
  for (int k = 0; k < 30; ++k) REQUIRE(f.update(k / 30.0, Vec3(0.5 * k / 30.0, 0, 0)) == UpdateResult::Accepted);
  const double t = 29 / 30.0;
  CHECK(f.update(t + 1 / 30.0, Vec3(0.5, 0.05, 0)) == UpdateResult::Gated);  // 5 cm off: an outlier
  Mat3 c1, c2;
  f.predict(t + 0.05, &c1);
  f.predict(t + 0.3, &c2);
  CHECK(c2.trace() > c1.trace());  // a gap costs certainty
  CHECK(f.active(t + 0.3));
  CHECK_FALSE(f.active(t + 0.6));
  CHECK(f.update(t - 0.5, Vec3::Zero()) == UpdateResult::OutOfOrder);
  CHECK(f.update(t + 0.1, Vec3(NAN, 0, 0)) == UpdateResult::Invalid);
  CHECK(f.update(t + 1.0, Vec3(2, 0, 0)) == UpdateResult::Dropped);  // after the silence: a new track starts here
  CHECK((*f.predict(t + 1.0) - Vec3(2, 0, 0)).norm() < 1e-9);
  PointFilter none;
  CHECK_FALSE(none.predict(1.0));
}
