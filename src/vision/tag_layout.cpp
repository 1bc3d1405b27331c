#include "vgrip/vision/tag_layout.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <stdexcept>

namespace vgrip {

TagPlacement tag_from_corners(int id, const std::array<Vec3, 4>& c, TagFamily family) {
  for (const Vec3& p : c)
    if (!p.allFinite()) throw std::invalid_argument("tag " + std::to_string(id) + ": a corner is not finite");
  double side = 0;
  for (int k = 0; k < 4; ++k) side += 0.25 * (c[(k + 1) % 4] - c[k]).norm();
  if (!(side >= 1e-3)) throw std::invalid_argument("tag " + std::to_string(id) + ": its sides are under 1 mm");
  for (int k = 0; k < 4; ++k)
    if (std::abs((c[(k + 1) % 4] - c[k]).norm() - side) > 0.01 * side)
      throw std::invalid_argument("tag " + std::to_string(id) + ": its sides differ by over 1 %: not a square");
  for (int k = 0; k < 2; ++k)
    if (std::abs((c[k + 2] - c[k]).norm() - std::sqrt(2.0) * side) > 0.01 * side)
      throw std::invalid_argument("tag " + std::to_string(id) + ": its diagonals are not a square's");
  // Tag frame: x along the top edge, y down the left edge, z = x cross y (into the part), at the centre.
  const Vec3 x = ((c[1] - c[0]) + (c[2] - c[3])).normalized();
  const Vec3 y0 = (c[3] - c[0]) + (c[2] - c[1]);
  const Vec3 y = (y0 - y0.dot(x) * x).normalized();
  const Vec3 centre = 0.25 * (c[0] + c[1] + c[2] + c[3]);
  for (const Vec3& p : c)
    if (std::abs((p - centre).dot(x.cross(y))) > 0.01 * side)
      throw std::invalid_argument("tag " + std::to_string(id) + ": its corners are not in one plane");
  TagPlacement t;
  t.id = id;
  t.family = family;
  t.size = side;
  t.X_WT = Transform::Identity();
  t.X_WT.linear().col(0) = x;
  t.X_WT.linear().col(1) = y;
  t.X_WT.linear().col(2) = x.cross(y);
  t.X_WT.translation() = centre;
  return t;
}

TagLayout load_tag_layout(const std::string& path) {
  auto fail = [&](const std::string& what) { return std::runtime_error("tag layout " + path + ": " + what); };
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw fail("cannot read the file");
  } catch (const YAML::Exception& e) {
    throw fail(e.what());
  }
  TagLayout out;
  try {
    if (!root.IsMap() || !root["family"] || !root["tags"]) throw fail("needs `family` and `tags`");
    try {
      out.family = parse_tag_family(root["family"].as<std::string>());
    } catch (const std::invalid_argument& e) {
      throw fail(e.what());
    }
    const YAML::Node tags = root["tags"];
    if (!tags.IsSequence() || tags.size() == 0) throw fail("`tags` must list at least one tag");
    std::set<int> ids;
    for (std::size_t i = 0; i < tags.size(); ++i) {
      const YAML::Node t = tags[i];
      const std::string entry = "tag entry " + std::to_string(i + 1);
      if (!t.IsMap() || !t["id"] || !t["corners"]) throw fail(entry + " needs `id` and `corners`");
      const int id = t["id"].as<int>();
      if (id < 0 || id >= tag_family_size(out.family))
        throw fail(entry + ": " + to_string(out.family) + " has no id " + std::to_string(id));
      if (!ids.insert(id).second) throw fail(entry + ": id " + std::to_string(id) + " given twice");
      const YAML::Node c = t["corners"];
      if (!c.IsSequence() || c.size() != 4) throw fail(entry + ": `corners` must be 4 points");
      std::array<Vec3, 4> p;
      for (std::size_t k = 0; k < 4; ++k) {
        if (!c[k].IsSequence() || c[k].size() != 3) throw fail(entry + ": each corner is [x, y, z]");
        p[k] = Vec3(c[k][0].as<double>(), c[k][1].as<double>(), c[k][2].as<double>());
      }
      try {
        out.tags.push_back(tag_from_corners(id, p, out.family));
      } catch (const std::invalid_argument& e) {
        throw fail(entry + ": " + e.what());
      }
    }
  } catch (const YAML::Exception& e) {
    throw fail(e.what());
  }
  return out;
}

void save_tag_layout(const TagLayout& layout, const std::string& path) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::Comment("corners: the tag-size square of each tag in the model's frame, m; top-left, top-right, bottom-right, "
                     "bottom-left of the printed face read upright");
  e << YAML::BeginMap << YAML::Key << "family" << YAML::Value << to_string(layout.family) << YAML::Key << "tags" << YAML::Value
    << YAML::BeginSeq;
  for (const TagPlacement& t : layout.tags) {
    e << YAML::BeginMap << YAML::Key << "id" << YAML::Value << t.id << YAML::Key << "corners" << YAML::Value << YAML::Flow
      << YAML::BeginSeq;
    for (const Vec3& p : t.corners_W()) e << YAML::Flow << YAML::BeginSeq << p.x() << p.y() << p.z() << YAML::EndSeq;
    e << YAML::EndSeq << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  std::ofstream f(path);
  f << e.c_str() << "\n";
  if (!f) throw std::runtime_error("tag layout: cannot write " + path);
}

}  // namespace vgrip
