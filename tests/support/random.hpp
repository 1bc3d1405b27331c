// Seeded random rotations, transforms and points for property tests.
#pragma once

#include <random>

#include "vgrip/geometry/rotation.hpp"

namespace vgrip::test {

/// Uniform random rotation (normalised Gaussian quaternion).
inline Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return rotation_from_quat(Quaternion{n(rng), n(rng), n(rng), n(rng)}.normalized());
}

inline Transform random_transform(std::mt19937& rng, double max_t = 1.0) {
  std::uniform_real_distribution<double> u(-max_t, max_t);
  Transform X = Transform::Identity();
  X.linear() = random_rotation(rng);
  X.translation() = Vec3(u(rng), u(rng), u(rng));
  return X;
}

inline double max_abs_diff(const Transform& a, const Transform& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

}  // namespace vgrip::test
