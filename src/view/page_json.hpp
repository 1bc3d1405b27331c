// How the viewer's JSON writes a transform (16 numbers, row-major, as three.js Matrix4.set takes them) and
// a point. Private to the view module.
#pragma once

#include <nlohmann/json.hpp>

#include "vgrip/geometry/transform.hpp"

namespace vgrip::view {

inline nlohmann::json mat16(const Transform& X) {
  nlohmann::json a = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(X.matrix()(r, c));
  return a;
}
inline nlohmann::json vec3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace vgrip::view
