#include "frame_command.hpp"
#include "report_errors.hpp"

#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/units.hpp"
#include "vgrip/geometry/rotation.hpp"

namespace vgrip::apps {

namespace {

struct FrameArgs {
  std::string kuka;
  std::string matrix;
  std::vector<double> quat_wxyz;
  std::vector<double> xyz_mm;
  bool json = false;
};

std::vector<double> parse_numbers(const std::string& text, const char* what) {
  std::string s = text;
  for (char& c : s)
    if (c == ',' || c == '[' || c == ']' || c == ';') c = ' ';
  std::istringstream is(s);
  std::vector<double> v;
  std::string tok;
  while (is >> tok) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') throw std::invalid_argument(std::string(what) + ": not a number: " + tok);
    v.push_back(x);
  }
  return v;
}

Transform input_transform(const FrameArgs& a) {
  const int given = !a.kuka.empty() + !a.matrix.empty() + !a.quat_wxyz.empty();
  if (given != 1) throw std::invalid_argument("give exactly one of --kuka, --matrix, --quat-wxyz");
  if (!a.kuka.empty()) return transform_from_kuka(parse_kuka_frame(a.kuka));
  if (!a.matrix.empty()) {
    const std::vector<double> m = parse_numbers(a.matrix, "--matrix");
    if (m.size() != 16) throw std::invalid_argument("--matrix needs 16 numbers, got " + std::to_string(m.size()));
    return transform_from_row_major(m.data(), "--matrix");
  }
  if (a.xyz_mm.size() != 3) throw std::invalid_argument("--quat-wxyz needs --xyz-mm X Y Z");
  const Quaternion q{a.quat_wxyz[0], a.quat_wxyz[1], a.quat_wxyz[2], a.quat_wxyz[3]};
  if (!std::isfinite(q.norm()) || std::abs(q.norm() - 1.0) > 1e-6)
    throw std::invalid_argument("--quat-wxyz is not a unit quaternion (norm " + std::to_string(q.norm()) + ")");
  return make_transform(rotation_from_quat(q), Vec3(a.xyz_mm[0], a.xyz_mm[1], a.xyz_mm[2]) * 1e-3);
}

// Fixed 6 decimals, trailing zeros and "-0" trimmed: tiny rounding residue prints as 0.
std::string num(double v) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(6) << v;
  std::string s = os.str();
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

void print_report(const Transform& X, bool json) {
  const EulerSolutions e = euler_zyx_from_rotation(X.linear());
  const Quaternion q = quat_from_rotation(X.linear());
  const Vec3 p_mm = X.translation() * 1e3;
  double m[16];
  transform_to_row_major(X, m);
  if (json) {
    nlohmann::json j;
    j["X"] = std::vector<double>(m, m + 16);
    j["quat_wxyz"] = {q.w, q.x, q.y, q.z};
    j["xyz_mm"] = {p_mm.x(), p_mm.y(), p_mm.z()};
    j["abc_deg"] = nlohmann::json::array();
    for (const EulerZYX& s : e.solutions) j["abc_deg"].push_back({s.A * kDegPerRad, s.B * kDegPerRad, s.C * kDegPerRad});
    j["gimbal_lock"] = e.gimbal_lock;
    std::cout << j.dump() << "\n";
    return;
  }
  std::cout << "X (row-major, metres):\n";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) std::cout << "  " << std::setw(12) << num(m[4 * r + c]);
    std::cout << "\n";
  }
  std::cout << "quat_wxyz: " << num(q.w) << " " << num(q.x) << " " << num(q.y) << " " << num(q.z) << "\n";
  std::cout << "xyz_mm: " << num(p_mm.x()) << " " << num(p_mm.y()) << " " << num(p_mm.z()) << "\n";
  for (int i = 0; i < 2; ++i) {
    const EulerZYX& s = e.solutions[i];
    std::cout << "abc_deg[" << i << "]: " << num(s.A * kDegPerRad) << " " << num(s.B * kDegPerRad) << " " << num(s.C * kDegPerRad)
              << "   KUKA " << format_kuka_frame({p_mm.x(), p_mm.y(), p_mm.z(), s.A * kDegPerRad, s.B * kDegPerRad, s.C * kDegPerRad})
              << "\n";
  }
  std::cout << "gimbal_lock: " << (e.gimbal_lock ? "true (only A-C or A+C is defined; B = +-90 deg)" : "false")
            << "\n";
}

}  // namespace

void add_frame_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<FrameArgs>();
  CLI::App* cmd = app.add_subcommand("frame", "Convert a pose between KUKA {X,Y,Z,A,B,C}, 4x4 matrix and quaternion");
  cmd->add_option("--kuka", args->kuka, "KUKA frame, mm and deg: \"{X 1200.5, Y -30, Z 850, A 90, B 0, C 180}\"");
  cmd->add_option("--matrix", args->matrix, "16 numbers, row-major 4x4, metres");
  cmd->add_option("--quat-wxyz", args->quat_wxyz, "unit quaternion W X Y Z (with --xyz-mm)")->expected(4);
  cmd->add_option("--xyz-mm", args->xyz_mm, "position X Y Z in mm (with --quat-wxyz)")->expected(3);
  cmd->add_flag("--json", args->json, "print one JSON object");
  cmd->callback([args, &exit_code] {
    exit_code = report_errors("frame", [&] {
      print_report(input_transform(*args), args->json);
      return 0;
    });
  });
}

}  // namespace vgrip::apps
