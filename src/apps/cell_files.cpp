#include "cell_files.hpp"

#include <yaml-cpp/yaml.h>

#include <sstream>
#include <stdexcept>

namespace vgrip::apps {

Transform parse16(const std::string& text, const char* what) {
  std::istringstream in(text);
  double m[16];
  for (double& x : m)
    if (!(in >> x)) throw std::invalid_argument(std::string(what) + ": 16 numbers expected (row-major 4x4, metres)");
  return transform_from_row_major(m, what);
}

Transform hand_eye_from_file(const std::string& path, const std::string& key) {
  YAML::Node n;
  try {
    n = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (!n.IsMap()) throw std::runtime_error(path + ": a YAML mapping with " + key + " expected (the output of vgrip calibrate hand-eye)");
  if (!n[key] || !n[key].IsSequence() || n[key].size() != 16)
    throw std::runtime_error(path + ": no " + key + " with 16 numbers (the output of vgrip calibrate hand-eye)");
  double m[16];
  try {
    for (int i = 0; i < 16; ++i) m[i] = n[key][i].as<double>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error(path + ": " + key + " holds something that is not a number");
  }
  return transform_from_row_major(m, key.c_str());
}

}  // namespace vgrip::apps
