#include "vgrip/camera/camera_io.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <optional>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace vgrip {

namespace {
[[noreturn]] void fail(const std::string& path, const std::string& why) {
  throw std::runtime_error("camera file " + path + ": " + why);
}

PinholeCamera from_arrays(const std::string& path, int w, int h, const std::vector<double>& K,
                          const std::vector<double>& D) {
  if (K.size() != 9) fail(path, "camera matrix needs 9 numbers, got " + std::to_string(K.size()));
  if (D.size() != 4 && D.size() != 5 && D.size() != 8 && D.size() != 0)
    fail(path, "distortion needs 0, 4, 5 or 8 numbers, got " + std::to_string(D.size()));
  for (std::size_t i = 5; i < D.size(); ++i)
    if (D[i] != 0) fail(path, "rational distortion (k4..k6) is not supported");
  PinholeCamera cam;
  cam.width = w;
  cam.height = h;
  Mat3 Km;
  Km << K[0], K[1], K[2], K[3], K[4], K[5], K[6], K[7], K[8];
  try {
    cam.intr = Intrinsics::from_K(Km);
  } catch (const std::invalid_argument& e) {
    fail(path, e.what());
  }
  double d[5] = {0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < D.size() && i < 5; ++i) d[i] = D[i];
  cam.dist = {d[0], d[1], d[2], d[3], d[4]};
  try {
    cam.validate();
  } catch (const std::invalid_argument& e) {
    fail(path, e.what());
  }
  return cam;
}

std::vector<double> mat_values(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  d = d.reshape(1, 1);
  return std::vector<double>(d.begin<double>(), d.end<double>());
}
}  // namespace

PinholeCamera load_camera_opencv(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) fail(path, "cannot open");
  } catch (const cv::Exception& e) {
    fail(path, std::string("not a valid OpenCV FileStorage file: ") + e.what());
  }
  cv::Mat K, D;
  int w = 0, h = 0;
  fs["camera_matrix"] >> K;
  fs["distortion_coefficients"] >> D;
  fs["image_width"] >> w;
  fs["image_height"] >> h;
  if (K.empty()) fail(path, "missing camera_matrix");
  if (w <= 0 || h <= 0) fail(path, "missing or bad image_width / image_height");
  return from_arrays(path, w, h, mat_values(K), D.empty() ? std::vector<double>{} : mat_values(D));
}

void save_camera_opencv(const PinholeCamera& cam, const std::string& path) {
  cam.validate();
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw std::runtime_error("camera file " + path + ": cannot write");
  const Mat3 K = cam.intr.K();
  cv::Mat Km(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Km.at<double>(r, c) = K(r, c);
  cv::Mat D = (cv::Mat_<double>(1, 5) << cam.dist.k1, cam.dist.k2, cam.dist.p1, cam.dist.p2, cam.dist.k3);
  fs << "image_width" << cam.width << "image_height" << cam.height << "camera_matrix" << Km
     << "distortion_coefficients" << D;
}

PinholeCamera load_camera_ros(const std::string& path) {
  YAML::Node n;
  try {
    n = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail(path, std::string("not valid YAML: ") + e.what());
  }
  try {
    if (!n["camera_matrix"] || !n["camera_matrix"]["data"]) fail(path, "missing camera_matrix.data");
    const std::string model = n["distortion_model"] ? n["distortion_model"].as<std::string>() : "plumb_bob";
    if (model != "plumb_bob" && model != "radtan")
      fail(path, "distortion_model " + model + " is not supported (plumb_bob only)");
    std::vector<double> D;
    if (n["distortion_coefficients"] && n["distortion_coefficients"]["data"])
      D = n["distortion_coefficients"]["data"].as<std::vector<double>>();
    if (!n["image_width"] || !n["image_height"]) fail(path, "missing image_width / image_height");
    return from_arrays(path, n["image_width"].as<int>(), n["image_height"].as<int>(),
                       n["camera_matrix"]["data"].as<std::vector<double>>(), D);
  } catch (const YAML::Exception& e) {
    fail(path, std::string("malformed value: ") + e.what());
  }
}

void save_camera_ros(const PinholeCamera& cam, const std::string& path, const std::string& camera_name) {
  cam.validate();
  const Mat3 K = cam.intr.K();
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  auto matrix = [&](const char* key, int rows, int cols, const std::vector<double>& data) {
    out << YAML::Key << key << YAML::Value << YAML::BeginMap << YAML::Key << "rows" << YAML::Value << rows
        << YAML::Key << "cols" << YAML::Value << cols << YAML::Key << "data" << YAML::Value << YAML::Flow
        << data << YAML::EndMap;
  };
  out << YAML::BeginMap;
  out << YAML::Key << "image_width" << YAML::Value << cam.width;
  out << YAML::Key << "image_height" << YAML::Value << cam.height;
  out << YAML::Key << "camera_name" << YAML::Value << camera_name;
  matrix("camera_matrix", 3, 3, {K(0, 0), K(0, 1), K(0, 2), K(1, 0), K(1, 1), K(1, 2), 0, 0, 1});
  out << YAML::Key << "distortion_model" << YAML::Value << "plumb_bob";
  matrix("distortion_coefficients", 1, 5, {cam.dist.k1, cam.dist.k2, cam.dist.p1, cam.dist.p2, cam.dist.k3});
  matrix("rectification_matrix", 3, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1});
  matrix("projection_matrix", 3, 4, {K(0, 0), K(0, 1), K(0, 2), 0, K(1, 0), K(1, 1), K(1, 2), 0, 0, 0, 1, 0});
  out << YAML::EndMap;
  std::ofstream f(path);
  if (!f) throw std::runtime_error("camera file " + path + ": cannot write");
  f << out.c_str() << "\n";
}

VispDistortionFit fit_visp_distortion(const PinholeCamera& cam) {
  cam.validate();
  VispDistortionFit fit;
  if (cam.dist.is_zero()) return fit;
  // Pairs (ideal x, distorted x_d), normalised, on a 33 x 25 grid over the image.
  std::vector<std::pair<Vec2, Vec2>> pts;
  for (int i = 0; i <= 32; ++i)
    for (int j = 0; j <= 24; ++j) {
      const Vec2 px(cam.width * i / 32.0, cam.height * j / 24.0);
      const auto x = cam.undistort(px);
      if (x) pts.emplace_back(*x, cam.distorted_normalized_from_pixel(px));
    }
  // Linear least squares in pixels: fx (x_d - x (1 + kud r^2)) per axis (fy for y); the same for kdu.
  const Vec2 f(cam.intr.fx, cam.intr.fy);
  double a = 0, b = 0, c = 0, e = 0;
  for (const auto& [x, xd] : pts) {
    const double r2 = x.squaredNorm(), rd2 = xd.squaredNorm();
    for (int k = 0; k < 2; ++k) {
      a += std::pow(f[k] * x[k] * r2, 2), b += f[k] * x[k] * r2 * f[k] * (xd[k] - x[k]);
      c += std::pow(f[k] * xd[k] * rd2, 2), e += f[k] * xd[k] * rd2 * f[k] * (x[k] - xd[k]);
    }
  }
  fit.kud = a > 0 ? b / a : 0;
  fit.kdu = c > 0 ? e / c : 0;
  double ss_ud = 0, ss_du = 0;
  for (const auto& [x, xd] : pts) {
    const double eu = (f.array() * (x * (1 + fit.kud * x.squaredNorm()) - xd).array()).matrix().norm();
    const double ed = (f.array() * (xd * (1 + fit.kdu * xd.squaredNorm()) - x).array()).matrix().norm();
    ss_ud += eu * eu, ss_du += ed * ed;
    fit.kud_max_px = std::max(fit.kud_max_px, eu);
    fit.kdu_max_px = std::max(fit.kdu_max_px, ed);
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, pts.size()));
  fit.kud_rms_px = std::sqrt(ss_ud / n);
  fit.kdu_rms_px = std::sqrt(ss_du / n);
  return fit;
}

VispDistortionFit save_camera_visp(const PinholeCamera& cam, const std::string& path, const std::string& camera_name,
                                   double max_fit_px) {
  if (cam.intr.skew != 0)
    throw std::runtime_error("camera file " + path + ": ViSP's camera model has no skew (this camera's is " + std::to_string(cam.intr.skew) +
                             " px): write it as opencv or ros");
  const VispDistortionFit fit = fit_visp_distortion(cam);
  const double worst = std::max(fit.kud_max_px, fit.kdu_max_px);
  if (worst > max_fit_px) {
    char why[200];
    std::snprintf(why, sizeof why, "ViSP's one radial coefficient leaves up to %.2f px of this lens's Plumb Bob model (limit %.2f)",
                  worst, max_fit_px);
    throw std::runtime_error("camera file " + path + ": " + why + ": write it as opencv or ros");
  }
  std::ostringstream x;
  x.precision(17);
  x << "<?xml version=\"1.0\"?>\n<root>\n  <camera>\n    <name>" << camera_name << "</name>\n    <image_width>" << cam.width
    << "</image_width>\n    <image_height>" << cam.height << "</image_height>\n    <model>\n      <type>"
    << (cam.dist.is_zero() ? "perspectiveProjWithoutDistortion" : "perspectiveProjWithDistortion") << "</type>\n      <px>" << cam.intr.fx
    << "</px>\n      <py>" << cam.intr.fy << "</py>\n      <u0>" << cam.intr.cx << "</u0>\n      <v0>" << cam.intr.cy << "</v0>\n";
  if (!cam.dist.is_zero()) x << "      <kud>" << fit.kud << "</kud>\n      <kdu>" << fit.kdu << "</kdu>\n";
  x << "    </model>\n  </camera>\n</root>\n";
  std::ofstream f(path);
  if (!f) throw std::runtime_error("camera file " + path + ": cannot write");
  f << x.str();
  return fit;
}

namespace {

/// The text of the first <tag>...</tag> in s[from, to), or nullopt.
std::optional<std::string> xml_element(const std::string& s, const std::string& tag, std::size_t from = 0,
                                       std::size_t to = std::string::npos) {
  const std::size_t a = s.find("<" + tag + ">", from);
  if (a == std::string::npos || a >= to) return std::nullopt;
  const std::size_t b = s.find("</" + tag + ">", a);
  if (b == std::string::npos || (to != std::string::npos && b > to)) return std::nullopt;
  const std::size_t start = a + tag.size() + 2;
  return s.substr(start, b - start);
}

double xml_number(const std::string& path, const std::string& text, const std::string& tag) {
  std::istringstream in(text);
  double v;
  if (!(in >> v) || !std::isfinite(v)) fail(path, "<" + tag + "> is not a number: '" + text + "'");
  return v;
}

std::string read_all(const std::string& path) {
  std::ifstream f(path);
  if (!f) fail(path, "cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

PinholeCamera load_camera_visp(const std::string& path, const std::string& camera_name) {
  const std::string s = read_all(path);
  // The <camera> block: the named one (or the first) of a camera file, the one of a tracker's settings.
  std::size_t from = 0, to = std::string::npos;
  for (;;) {
    from = s.find("<camera>", from);
    if (from == std::string::npos) fail(path, camera_name.empty() ? "no <camera> block" : "no <camera> named " + camera_name);
    to = s.find("</camera>", from);
    if (to == std::string::npos) fail(path, "a <camera> block that does not end");
    const std::optional<std::string> name = xml_element(s, "name", from, to);
    if (camera_name.empty() || (name && *name == camera_name)) break;
    from = to;
  }
  // A camera file's models: the first of perspectiveProjWithoutDistortion / WithDistortion; a tracker's
  // settings hold px, py, u0, v0 in the block itself.
  std::size_t m_from = from, m_to = to;
  if (const std::size_t m = s.find("<model>", from); m != std::string::npos && m < to) {
    m_from = m;
    m_to = s.find("</model>", m);
  }
  const auto number = [&](const char* tag, bool required) -> std::optional<double> {
    const std::optional<std::string> t = xml_element(s, tag, m_from, m_to);
    if (!t) {
      if (required) fail(path, std::string("the camera has no <") + tag + ">");
      return std::nullopt;
    }
    return xml_number(path, *t, tag);
  };
  PinholeCamera cam;
  cam.intr.fx = *number("px", true);
  cam.intr.fy = *number("py", true);
  cam.intr.cx = *number("u0", true);
  cam.intr.cy = *number("v0", true);
  // ViSP's kud maps ideal to distorted pixels as Plumb Bob's k1 does (u = u0 + px x (1 + kud r^2)).
  if (const std::optional<std::string> type = xml_element(s, "type", m_from, m_to); type && *type == "perspectiveProjWithDistortion")
    cam.dist.k1 = number("kud", true).value();
  const std::optional<std::string> w = xml_element(s, "image_width", from, to), h = xml_element(s, "image_height", from, to);
  cam.width = w ? static_cast<int>(xml_number(path, *w, "image_width")) : 0;
  cam.height = h ? static_cast<int>(xml_number(path, *h, "image_height")) : 0;
  if (!(cam.intr.fx > 0 && cam.intr.fy > 0)) fail(path, "px and py must be positive");
  return cam;
}

PinholeCamera load_camera(const std::string& path) {
  const std::string s = read_all(path);
  if (s.find("distortion_model") != std::string::npos) return load_camera_ros(path);
  if (s.find("<camera>") != std::string::npos) return load_camera_visp(path);
  return load_camera_opencv(path);
}

}  // namespace vgrip
