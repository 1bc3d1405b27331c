#include "vgrip/calib/calib_file.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <limits>
#include <stdexcept>

#include "vgrip/calib/dataset.hpp"
#include "vgrip/geometry/kuka.hpp"

namespace vgrip {

void save_calib_file(const RigCalibration& c, const std::string& path, bool with_target) {
  YAML::Emitter out;
  out.SetDoublePrecision(std::numeric_limits<double>::max_digits10);  // a reader computes what the writer did
  out << YAML::BeginMap << YAML::Key << "method" << YAML::Value << c.method;
  out << YAML::Key << "eye_to_hand" << YAML::Value << c.eye_to_hand;
  const std::string prefix = c.eye_to_hand ? "X_R" : "X_F";
  for (const auto& [cam, X] : c.X_hand) out << YAML::Key << prefix + cam << YAML::Value << YAML::Flow << row_major(X);
  if (with_target) out << YAML::Key << (c.eye_to_hand ? "X_FT" : "X_RT") << YAML::Value << YAML::Flow << row_major(c.X_target);
  out << YAML::Key << "kuka" << YAML::Value << YAML::BeginMap;
  for (const auto& [cam, X] : c.X_hand) out << YAML::Key << prefix + cam << YAML::Value << format_kuka_frame(kuka_from_transform(X));
  out << YAML::EndMap << YAML::EndMap;
  std::ofstream f(path);
  f << out.c_str() << "\n";
  if (!f) throw std::runtime_error("cannot write " + path);
}

Transform load_calib_frame(const std::string& path, const std::string& key) {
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

}  // namespace vgrip
