#include "vgrip/vision/part_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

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

BoxPartModel BoxPartModel::with_tags(const Vec3& size, int first_id, double fill, TagFamily family) {
  BoxPartModel m;
  m.size = size;
  const auto fs = faces(size);
  for (int i = 0; i < 6; ++i) {
    const double side = std::min(fs[i].w, fs[i].h), printed = fill * side / tag_border_fraction(family);
    if (!(printed <= side)) {
      char msg[200];
      std::snprintf(msg, sizeof msg, "box part: a %s tag of %.3g mm on a %.3g mm face is printed %.3g mm wide: it does not fit (a smaller fill)",
                    to_string(family), fill * side * 1e3, side * 1e3, printed * 1e3);
      throw std::invalid_argument(msg);
    }
  }
  for (int i = 0; i < 6; ++i)
    m.tags.push_back(
        {first_id + i, apriltag_texture(family, first_id + i, 10), fill * std::min(fs[i].w, fs[i].h), fs[i].X_WF, family});
  return m;
}

std::vector<TexturedQuad> BoxPartModel::quads(const Transform& X_CW) const {
  std::vector<TexturedQuad> out;
  if (!face_grays.empty() && face_grays.size() != 6) throw std::invalid_argument("box part: face_grays needs one grey per face, 6");
  std::shared_ptr<const GrayImage> paint = face_texture ? face_texture : std::make_shared<GrayImage>(4, 4, face_gray);
  int i = 0;
  for (const Face& f : faces(size)) {
    TexturedQuad q;
    q.texture = face_texture || face_grays.empty() ? paint : std::make_shared<GrayImage>(4, 4, face_grays[static_cast<std::size_t>(i)]);
    ++i;
    const double a = 0.5 * f.w, b = 0.5 * f.h;
    const Vec3 c[4] = {Vec3(-a, -b, 0), Vec3(a, -b, 0), Vec3(a, b, 0), Vec3(-a, b, 0)};
    for (int k = 0; k < 4; ++k) q.corners_C[k] = X_CW * (f.X_WF * c[k]);
    out.push_back(q);
  }
  for (const TagPlacement& t : tags) {
    TexturedQuad q;
    q.texture = t.texture ? t.texture : apriltag_texture(t.family, t.id, 10);
    const double h = 0.5 * t.size / tag_border_fraction(t.family);
    const Vec3 c[4] = {Vec3(-h, -h, -1e-4), Vec3(h, -h, -1e-4), Vec3(h, h, -1e-4), Vec3(-h, h, -1e-4)};  // just off the face
    for (int k = 0; k < 4; ++k) q.corners_C[k] = X_CW * (t.X_WT * c[k]);
    out.push_back(q);
  }
  return out;
}

std::array<Vec3, 8> BoxPartModel::corners() const {
  std::array<Vec3, 8> v;
  for (int i = 0; i < 8; ++i)
    v[i] = 0.5 * Vec3((i & 1) ? size.x() : -size.x(), (i & 2) ? size.y() : -size.y(), (i & 4) ? size.z() : -size.z());
  return v;
}

std::string BoxPartModel::cao() const {
  const std::array<Vec3, 8> v = corners();
  std::ostringstream out;
  out.precision(9);
  out << "V1\n# 3D points\n8\n";
  for (const Vec3& p : v) out << p.x() << " " << p.y() << " " << p.z() << "\n";
  out << "# 3D lines\n0\n# Faces from 3D lines\n0\n# Faces from 3D points\n6\n";
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {-1, 1}) {
      std::vector<int> f;  // the 4 corners on this face, then put in order around its outward normal
      for (int i = 0; i < 8; ++i)
        if ((v[i][axis] > 0) == (sign > 0)) f.push_back(i);
      const Vec3 n = static_cast<double>(sign) * Vec3::Unit(axis);
      const Vec3 c = 0.25 * (v[f[0]] + v[f[1]] + v[f[2]] + v[f[3]]);
      const Vec3 e1 = (v[f[0]] - c).normalized(), e2 = n.cross(e1);
      const auto angle = [&](int i) { return std::atan2((v[i] - c).dot(e2), (v[i] - c).dot(e1)); };
      std::sort(f.begin(), f.end(), [&](int a, int b) { return angle(a) < angle(b); });
      out << "4 " << f[0] << " " << f[1] << " " << f[2] << " " << f[3] << "\n";
    }
  out << "# 3D cylinders\n0\n# 3D circles\n0\n";
  return out.str();
}

}  // namespace vgrip
