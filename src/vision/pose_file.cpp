#include "vgrip/vision/pose_file.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "vgrip/geometry/rotation.hpp"

namespace vgrip {

Transform load_pose_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("pose file " + path + ": cannot open");
  std::vector<double> v;
  std::string word;
  while (f >> word) {
    char* end = nullptr;
    const double x = std::strtod(word.c_str(), &end);
    if (end == word.c_str() || *end != '\0' || !std::isfinite(x))
      throw std::runtime_error("pose file " + path + ": '" + word + "' is not a number");
    v.push_back(x);
  }
  if (v.size() == 6) {
    const Vec3 tu(v[3], v[4], v[5]);
    return make_transform(rotation_exp(tu), Vec3(v[0], v[1], v[2]));
  }
  if (v.size() == 16) {
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<std::size_t>(4 * r + c)];
    if (M.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) throw std::runtime_error("pose file " + path + ": the matrix's last row is not 0 0 0 1");
    const Mat3 R = M.topLeftCorner<3, 3>();
    if (!((R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-6 && R.determinant() > 0))
      throw std::runtime_error("pose file " + path + ": the matrix's rotation is not orthonormal");
    return make_transform(nearest_rotation(R), M.topRightCorner<3, 1>());
  }
  throw std::runtime_error("pose file " + path + ": " + std::to_string(v.size()) +
                           " numbers; a ViSP pose vector has 6 (t in m, theta-u in rad), a matrix 16");
}

std::string visp_pose_vector_csv(const Transform& X, int digits) {
  const Vec3 t = X.translation(), tu = rotation_log(X.linear());
  std::string out;
  char buf[64];
  for (int i = 0; i < 6; ++i) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, i < 3 ? t[i] : tu[i - 3]);
    out += (i ? "," : "") + std::string(buf);
  }
  return out;
}

}  // namespace vgrip
