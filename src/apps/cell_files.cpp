#include "cell_files.hpp"

#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "vgrip/calib/calib_file.hpp"
#include "vgrip/camera/camera_io.hpp"
#include "vgrip/nodes/taught_cell.hpp"

namespace vgrip::apps {

Transform parse16(const std::string& text, const char* what) {
  std::istringstream in(text);
  double m[16];
  for (double& x : m)
    if (!(in >> x)) throw std::invalid_argument(std::string(what) + ": 16 numbers expected (row-major 4x4, metres)");
  return transform_from_row_major(m, what);
}

msgs::CellDescription load_cell_files(const std::string& dir, const std::string& who) {
  msgs::CellDescription c;
  if (dir.empty()) {
    std::fprintf(stderr, "%s: no --cell DIR: no cameras, taught grip or belt described, the part a 0.2 x 0.15 x 0.1 m box\n", who.c_str());
    return c;
  }
  namespace fs = std::filesystem;
  const auto at = [&](const char* name) { return (fs::path(dir) / name).string(); };
  const auto have = [&](const char* name) {
    if (fs::exists(at(name))) return true;
    std::fprintf(stderr, "%s: %s not in %s: left out of the cell's description\n", who.c_str(), name, dir.c_str());
    return false;
  };
  if (have("camera1.yaml") && have("hand_eye.yaml")) {
    c.cameras.push_back({load_camera(at("camera1.yaml")), load_calib_frame(at("hand_eye.yaml"), "X_FC1")});
    if (fs::exists(at("camera2.yaml"))) c.cameras.push_back({load_camera(at("camera2.yaml")), load_calib_frame(at("hand_eye.yaml"), "X_FC2")});
  }
  if (have("taught_cell.yaml")) {
    const nodes::TaughtCell t = nodes::load_taught_cell(at("taught_cell.yaml"));
    c.X_FG = t.X_FG;
    c.X_WGb = t.X_WGb();
    c.X_WGa = t.X_WGa();
    c.symmetry = t.symmetry;
  }
  if (have("tracker.yaml")) {
    const YAML::Node y = YAML::LoadFile(at("tracker.yaml"));
    if (y["part-size"] && y["part-size"].size() == 3)
      for (int i = 0; i < 3; ++i) c.part_size[i] = y["part-size"][i].as<double>();
  }
  if (have("belt.yaml")) {
    const YAML::Node y = YAML::LoadFile(at("belt.yaml"));
    msgs::CellBelt b;
    for (int i = 0; i < 3; ++i) b.centre[i] = y["centre"][i].as<double>(), b.direction[i] = y["direction"][i].as<double>();
    b.direction.normalize();
    b.length = y["length"].as<double>();
    b.width = y["width"].as<double>();
    c.belt = b;
  }
  return c;
}

}  // namespace vgrip::apps
