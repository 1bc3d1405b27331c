#include "vgrip/nodes/taught_cell.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <stdexcept>

#include "vgrip/geometry/kuka.hpp"

namespace vgrip::nodes {

TaughtGrip TaughtCell::grip() const {
  TaughtGrip g = TaughtGrip::from_robot_poses(X_FC1, X_FG, X_RF_look, X_RGb, X_RGa);
  g.X_C1W = X_C1W;
  g.p_C1 = p_C1;
  return g;
}

namespace {

void emit_transform(YAML::Emitter& e, const char* key, const Transform& X) {
  e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) e << X(r, c);
  e << YAML::EndSeq;
  bool lock = false;
  const KukaFrame k = kuka_from_transform(X, &lock);
  e << YAML::Comment(format_kuka_frame(k, 2) + (lock ? " (gimbal lock: A and C share one axis)" : ""));
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("taught cell " + path + ": " + what);
}

std::vector<double> numbers(const YAML::Node& n, const std::string& path, const std::string& key, std::size_t count) {
  if (!n || !n.IsSequence() || n.size() != count) fail(path, key + " must be a list of " + std::to_string(count) + " numbers");
  std::vector<double> v;
  try {
    for (const auto& x : n) v.push_back(x.as<double>());
  } catch (const YAML::Exception&) {
    fail(path, key + " holds something that is not a number");
  }
  for (double x : v)
    if (!std::isfinite(x)) fail(path, key + " is not finite");
  return v;
}

Transform transform(const YAML::Node& root, const std::string& path, const char* key) {
  const std::vector<double> v = numbers(root[key], path, key, 16);
  try {
    return transform_from_row_major(v.data(), key);
  } catch (const std::invalid_argument& e) {
    fail(path, e.what());
  }
}

}  // namespace

void save_taught_cell(const TaughtCell& c, const std::string& path) {
  YAML::Emitter e;
  e << YAML::Comment("vgrip taught cell: 4x4 row-major transforms in metres; X_AB = pose of frame B in frame A");
  e << YAML::BeginMap;
  e << YAML::Key << "version" << YAML::Value << 1;
  e << YAML::Key << "q_look" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 6; ++i) e << c.q_look[i];
  e << YAML::EndSeq << YAML::Comment("rad, A1..A6");
  emit_transform(e, "X_RF_look", c.X_RF_look);
  emit_transform(e, "X_FC1", c.X_FC1);
  emit_transform(e, "X_FG", c.X_FG);
  emit_transform(e, "X_RGb", c.X_RGb);
  emit_transform(e, "X_RGa", c.X_RGa);
  emit_transform(e, "X_C1W", c.X_C1W);
  e << YAML::Key << "symmetry" << YAML::Value << c.symmetry;
  e << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
  for (std::size_t i = 0; i < c.p_C1.size(); ++i)
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "id" << YAML::Value << c.point_ids[i] << YAML::Key << "p_C1"
      << YAML::Value << YAML::Flow << YAML::BeginSeq << c.p_C1[i].x() << c.p_C1[i].y() << c.p_C1[i].z() << YAML::EndSeq
      << YAML::EndMap;
  e << YAML::EndSeq << YAML::EndMap;
  std::ofstream out(path);
  out << e.c_str() << "\n";
  if (!out) throw std::runtime_error("cannot write " + path);
}

TaughtCell load_taught_cell(const std::string& path) {
  YAML::Node n;
  try {
    n = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail(path, e.what());
  }
  if (!n.IsMap() || !n["version"] || n["version"].as<std::string>() != "1") fail(path, "version must be 1");
  TaughtCell c;
  const std::vector<double> q = numbers(n["q_look"], path, "q_look", 6);
  for (int i = 0; i < 6; ++i) c.q_look[i] = q[static_cast<std::size_t>(i)];
  c.X_RF_look = transform(n, path, "X_RF_look");
  c.X_FC1 = transform(n, path, "X_FC1");
  c.X_FG = transform(n, path, "X_FG");
  c.X_RGb = transform(n, path, "X_RGb");
  c.X_RGa = transform(n, path, "X_RGa");
  c.X_C1W = transform(n, path, "X_C1W");
  if (n["symmetry"]) {
    try {
      c.symmetry = n["symmetry"].as<int>();
    } catch (const YAML::Exception&) {
      fail(path, "symmetry must be an integer");
    }
    if (c.symmetry < 1 || c.symmetry > 8) fail(path, "symmetry must be 1 .. 8");
  }
  const YAML::Node pts = n["points"];
  if (pts && !pts.IsSequence()) fail(path, "points must be a list");
  for (std::size_t i = 0; pts && i < pts.size(); ++i) {
    const std::string key = "points[" + std::to_string(i) + "]";
    if (!pts[i].IsMap() || !pts[i]["id"]) fail(path, key + " needs id and p_C1");
    try {
      c.point_ids.push_back(pts[i]["id"].as<int>());
    } catch (const YAML::Exception&) {
      fail(path, key + ".id is not an integer");
    }
    const std::vector<double> p = numbers(pts[i]["p_C1"], path, key + ".p_C1", 3);
    c.p_C1.emplace_back(p[0], p[1], p[2]);
  }
  return c;
}

}  // namespace vgrip::nodes
