#include "vgrip/vision/part_model.hpp"

#include <algorithm>

namespace vgrip {

std::array<Vec3, 4> TagPlacement::corners_W() const {
  const double h = 0.5 * size;
  return {X_WT * Vec3(-h, -h, 0), X_WT * Vec3(h, -h, 0), X_WT * Vec3(h, h, 0), X_WT * Vec3(-h, h, 0)};
}

namespace {
// Frame of a face: origin at the face centre, z pointing into the box, x and y along the face's edges.
struct Face {
  Transform X_WF;
  double w, h;  // extents along the face's x and y
};

std::array<Face, 6> faces(const Vec3& s) {
  auto make = [](const Vec3& x, const Vec3& y, const Vec3& centre) {
    Transform X = Transform::Identity();
    X.linear().col(0) = x;
    X.linear().col(1) = y;
    X.linear().col(2) = x.cross(y);
    X.translation() = centre;
    return X;
  };
  const Vec3 h = 0.5 * s;
  // z = x cross y must point into the box (-outward normal).
  // Side faces have y pointing down (-z of the part), so a tag on them reads upright.
  return {Face{make(Vec3::UnitY(), -Vec3::UnitZ(), Vec3(h.x(), 0, 0)), s.y(), s.z()},    // +x face
          Face{make(-Vec3::UnitY(), -Vec3::UnitZ(), Vec3(-h.x(), 0, 0)), s.y(), s.z()},  // -x
          Face{make(-Vec3::UnitX(), -Vec3::UnitZ(), Vec3(0, h.y(), 0)), s.x(), s.z()},   // +y
          Face{make(Vec3::UnitX(), -Vec3::UnitZ(), Vec3(0, -h.y(), 0)), s.x(), s.z()},   // -y
          Face{make(Vec3::UnitX(), -Vec3::UnitY(), Vec3(0, 0, h.z())), s.x(), s.y()},    // +z (top)
          Face{make(Vec3::UnitX(), Vec3::UnitY(), Vec3(0, 0, -h.z())), s.x(), s.y()}};   // -z
}
}  // namespace

BoxPartModel BoxPartModel::with_tags(const Vec3& size, int first_id, double fill) {
  BoxPartModel m;
  m.size = size;
  const auto fs = faces(size);
  for (int i = 0; i < 6; ++i)
    m.tags.push_back({first_id + i, apriltag_36h11_texture(first_id + i, 10), fill * std::min(fs[i].w, fs[i].h), fs[i].X_WF});
  return m;
}

std::vector<TexturedQuad> BoxPartModel::quads(const Transform& X_CW) const {
  std::vector<TexturedQuad> out;
  std::shared_ptr<const GrayImage> paint = face_texture ? face_texture : std::make_shared<GrayImage>(4, 4, face_gray);
  for (const Face& f : faces(size)) {
    TexturedQuad q;
    q.texture = paint;
    const double a = 0.5 * f.w, b = 0.5 * f.h;
    const Vec3 c[4] = {Vec3(-a, -b, 0), Vec3(a, -b, 0), Vec3(a, b, 0), Vec3(-a, b, 0)};
    for (int k = 0; k < 4; ++k) q.corners_C[k] = X_CW * (f.X_WF * c[k]);
    out.push_back(q);
  }
  for (const TagPlacement& t : tags) {
    TexturedQuad q;
    q.texture = t.texture ? t.texture : apriltag_36h11_texture(t.id, 10);
    const double h = 0.5 * t.size / apriltag_36h11_black_fraction();
    const Vec3 c[4] = {Vec3(-h, -h, -1e-4), Vec3(h, -h, -1e-4), Vec3(h, h, -1e-4), Vec3(-h, h, -1e-4)};  // just off the face
    for (int k = 0; k < 4; ++k) q.corners_C[k] = X_CW * (t.X_WT * c[k]);
    out.push_back(q);
  }
  return out;
}

}  // namespace vgrip
