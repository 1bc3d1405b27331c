#include "vgrip/msgs/cell.hpp"

#include "vgrip/cell_t.hpp"
#include "vgrip/msgs/convert.hpp"

namespace vgrip::msgs {

namespace {
bool same(const Transform& a, const Transform& b) { return a.matrix() == b.matrix(); }
bool same(const std::optional<Transform>& a, const std::optional<Transform>& b) {
  return a.has_value() == b.has_value() && (!a || same(*a, *b));
}
}  // namespace

bool CellDescription::operator==(const CellDescription& o) const {
  const auto geo = [](const ArmGeometry& g) { return std::make_tuple(g.d1, g.a1, g.a2, g.a3, g.d4, g.d6); };
  if (geo(arm) != geo(o.arm) || cameras.size() != o.cameras.size() || !same(X_FG, o.X_FG) || !same(X_WGb, o.X_WGb) ||
      !same(X_WGa, o.X_WGa) || symmetry != o.symmetry || part_size != o.part_size || belt.has_value() != o.belt.has_value())
    return false;
  if (belt && (belt->centre != o.belt->centre || belt->direction != o.belt->direction || belt->length != o.belt->length ||
               belt->width != o.belt->width))
    return false;
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const PinholeCamera &a = cameras[i].cam, &b = o.cameras[i].cam;
    if (a.width != b.width || a.height != b.height || a.intr.fx != b.intr.fx || a.intr.fy != b.intr.fy || a.intr.skew != b.intr.skew ||
        a.intr.cx != b.intr.cx || a.intr.cy != b.intr.cy || !same(cameras[i].X_FC, o.cameras[i].X_FC))
      return false;
  }
  return true;
}

cell_t to_lcm(const CellDescription& c, std::int64_t utime, std::int64_t seq) {
  if (c.cameras.size() > static_cast<std::size_t>(kMaxCellCameras)) throw std::invalid_argument("cell_t: more than 8 cameras");
  cell_t m{};
  m.utime = utime;
  m.seq = seq;
  const double g[6] = {c.arm.d1, c.arm.a1, c.arm.a2, c.arm.a3, c.arm.d4, c.arm.d6};
  std::copy(g, g + 6, m.arm_geometry_m);
  m.num_cameras = static_cast<std::int32_t>(c.cameras.size());
  for (const CellCamera& k : c.cameras) {
    m.width.push_back(k.cam.width);
    m.height.push_back(k.cam.height);
    m.intrinsics.push_back({k.cam.intr.fx, k.cam.intr.fy, k.cam.intr.skew, k.cam.intr.cx, k.cam.intr.cy});
    std::vector<double> X(16);
    to_lcm(k.X_FC, X.data());
    m.X_FC.push_back(X);
  }
  to_lcm(c.X_FG, m.X_FG);
  m.has_grip = c.X_WGb && c.X_WGa;
  to_lcm(m.has_grip ? *c.X_WGb : Transform::Identity(), m.X_WGb);
  to_lcm(m.has_grip ? *c.X_WGa : Transform::Identity(), m.X_WGa);
  m.symmetry = static_cast<std::int8_t>(c.symmetry);
  for (int i = 0; i < 3; ++i) m.part_size_m[i] = c.part_size[i];
  m.has_belt = c.belt.has_value();
  const CellBelt b = c.belt.value_or(CellBelt{});
  for (int i = 0; i < 3; ++i) m.belt_centre_R[i] = b.centre[i], m.belt_direction_R[i] = b.direction[i];
  m.belt_length_m = b.length;
  m.belt_width_m = b.width;
  return m;
}

CellDescription from_lcm(const cell_t& m) {
  CellDescription c;
  c.arm = {m.arm_geometry_m[0], m.arm_geometry_m[1], m.arm_geometry_m[2], m.arm_geometry_m[3], m.arm_geometry_m[4], m.arm_geometry_m[5]};
  for (int i = 0; i < m.num_cameras; ++i) {
    CellCamera k;
    k.cam.width = m.width[i];
    k.cam.height = m.height[i];
    k.cam.intr = {m.intrinsics[i][0], m.intrinsics[i][1], m.intrinsics[i][2], m.intrinsics[i][3], m.intrinsics[i][4]};
    k.X_FC = from_lcm(m.X_FC[i].data(), "X_FC");
    c.cameras.push_back(k);
  }
  c.X_FG = from_lcm(m.X_FG, "X_FG");
  if (m.has_grip) c.X_WGb = from_lcm(m.X_WGb, "X_WGb"), c.X_WGa = from_lcm(m.X_WGa, "X_WGa");
  c.symmetry = m.symmetry;
  c.part_size = Vec3(m.part_size_m[0], m.part_size_m[1], m.part_size_m[2]);
  if (m.has_belt)
    c.belt = CellBelt{Vec3(m.belt_centre_R[0], m.belt_centre_R[1], m.belt_centre_R[2]),
                      Vec3(m.belt_direction_R[0], m.belt_direction_R[1], m.belt_direction_R[2]), m.belt_length_m, m.belt_width_m};
  return c;
}

}  // namespace vgrip::msgs
