#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/units.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>

namespace vgrip {

namespace {

[[noreturn]] void fail(const std::string& text, const std::string& why) {
  throw std::invalid_argument("KUKA frame \"" + text + "\": " + why);
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

bool ignored_key(const std::string& k) {
  if (k == "S" || k == "T") return true;
  return k.size() == 2 && k[0] == 'E' && k[1] >= '1' && k[1] <= '6';
}
}  // namespace

KukaFrame parse_kuka_frame(const std::string& text) {
  const auto open = text.find('{');
  const auto close = text.rfind('}');
  if (open == std::string::npos || close == std::string::npos || close < open)
    fail(text, "expected a brace-enclosed list like {X 0, Y 0, Z 0, A 0, B 0, C 0}");
  for (std::size_t i = close + 1; i < text.size(); ++i)
    if (!std::isspace(static_cast<unsigned char>(text[i]))) fail(text, "unexpected text after '}'");
  // Prefix: nothing, or a type name such as FRAME, POS, E6POS, optionally followed by ':'.
  std::string prefix = text.substr(0, open);
  while (!prefix.empty() && std::isspace(static_cast<unsigned char>(prefix.back()))) prefix.pop_back();
  if (!prefix.empty() && prefix.back() == ':') prefix.pop_back();
  std::size_t ps = 0;
  while (ps < prefix.size() && std::isspace(static_cast<unsigned char>(prefix[ps]))) ++ps;
  for (std::size_t i = ps; i < prefix.size(); ++i)
    if (!std::isalnum(static_cast<unsigned char>(prefix[i])) && prefix[i] != '_')
      fail(text, "unexpected text before '{'");

  std::map<std::string, double> values;
  std::stringstream body(text.substr(open + 1, close - open - 1));
  std::string item;
  while (std::getline(body, item, ',')) {
    std::istringstream is(item);
    std::string key, num, extra;
    if (!(is >> key)) fail(text, "empty entry between commas");
    if (!(is >> num)) fail(text, "key " + key + " has no value");
    if (is >> extra) fail(text, "entry \"" + item + "\" has more than a key and a number");
    key = upper(key);
    char* end = nullptr;
    const double v = std::strtod(num.c_str(), &end);
    if (end == num.c_str() || *end != '\0') fail(text, "value of " + key + " is not a number: " + num);
    if (!std::isfinite(v)) fail(text, "value of " + key + " is not finite");
    if (ignored_key(key)) continue;
    if (key.size() != 1 || std::string("XYZABC").find(key[0]) == std::string::npos)
      fail(text, "unknown key " + key + " (expected X, Y, Z, A, B, C)");
    if (!values.emplace(key, v).second) fail(text, "key " + key + " given twice");
  }
  for (const char* k : {"X", "Y", "Z", "A", "B", "C"})
    if (!values.count(k)) fail(text, std::string("key ") + k + " is missing");
  return {values["X"], values["Y"], values["Z"], values["A"], values["B"], values["C"]};
}

std::string format_kuka_frame(const KukaFrame& f, int decimals) {
  auto num = [decimals](double v) {
    std::ostringstream os;
    os << std::fixed << std::setprecision(decimals) << v;
    std::string s = os.str();
    if (s.find('.') != std::string::npos) {
      while (s.back() == '0') s.pop_back();
      if (s.back() == '.') s.pop_back();
    }
    if (s == "-0") s = "0";
    return s;
  };
  return "{X " + num(f.x_mm) + ", Y " + num(f.y_mm) + ", Z " + num(f.z_mm) + ", A " + num(f.a_deg) + ", B " +
         num(f.b_deg) + ", C " + num(f.c_deg) + "}";
}

Transform transform_from_kuka(const KukaFrame& f) {
  const Mat3 R = rotation_from_euler_zyx({f.a_deg * kDeg, f.b_deg * kDeg, f.c_deg * kDeg});
  return make_transform(R, Vec3(f.x_mm, f.y_mm, f.z_mm) * 1e-3);
}

KukaFrame kuka_from_transform(const Transform& X, bool* gimbal_lock) {
  const EulerSolutions s = euler_zyx_from_rotation(X.linear());
  if (gimbal_lock) *gimbal_lock = s.gimbal_lock;
  const Vec3 p = X.translation() * 1e3;
  const EulerZYX& e = s.solutions[0];
  return {p.x(), p.y(), p.z(), e.A / kDeg, e.B / kDeg, e.C / kDeg};
}

}  // namespace vgrip
