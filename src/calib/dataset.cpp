#include "vgrip/calib/dataset.hpp"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "vgrip/calib/rig_calibration.hpp"
#include "vgrip/geometry/kuka.hpp"

namespace vgrip {

std::vector<Vec3> ChessboardTarget::corners() const {
  std::vector<Vec3> c;
  for (int i = 0; i < cols * rows; ++i) c.emplace_back((i % cols) * square, (i / cols) * square, 0.0);
  return c;
}

std::vector<double> row_major(const Transform& X) {
  std::vector<double> m(16);
  transform_to_row_major(X, m.data());
  return m;
}

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& where, const std::string& why) {
  throw std::runtime_error("dataset " + path + ": " + where + (where.empty() ? "" : ": ") + why);
}

std::vector<double> numbers(const YAML::Node& n, const std::string& path, const std::string& where, std::size_t count) {
  if (!n || !n.IsSequence()) fail(path, where, "expected a list of " + std::to_string(count) + " numbers");
  std::vector<double> v;
  try {
    v = n.as<std::vector<double>>();
  } catch (const YAML::Exception&) {
    fail(path, where, "expected numbers");
  }
  if (v.size() != count)
    fail(path, where, "expected " + std::to_string(count) + " numbers, got " + std::to_string(v.size()));
  for (double x : v)
    if (!std::isfinite(x)) fail(path, where, "value is not finite");
  return v;
}

uchar sample(const cv::Mat& img, const Vec2& p) {
  const int x = std::clamp(static_cast<int>(std::lround(p.x())), 0, img.cols - 1);
  const int y = std::clamp(static_cast<int>(std::lround(p.y())), 0, img.rows - 1);
  return img.at<uchar>(y, x);
}

}  // namespace

namespace {
std::optional<std::vector<Vec2>> detect_chessboard(const cv::Mat& raw, const ChessboardTarget& t, const PinholeCamera* cam) {
  // With a lens model the corners are found in the undistorted image and put back through the lens:
  // cv::findChessboardCornersSB fits straight edges, and on rendered views through a strongly distorting
  // lens (k1 = -0.21) its corners came out 0.1 % too close to the image centre (scale 0.9986-0.9991 over
  // four views; 0.9999-1.0003 on the same views undistorted first).
  const bool undistort = cam && !cam->dist.is_zero();
  if (cam && (raw.cols != cam->width || raw.rows != cam->height))
    throw std::runtime_error("image is " + std::to_string(raw.cols) + "x" + std::to_string(raw.rows) + ", the camera " +
                             std::to_string(cam->width) + "x" + std::to_string(cam->height));
  cv::Mat img = raw;
  if (undistort) {
    cv::Mat mx(raw.rows, raw.cols, CV_32FC1), my(raw.rows, raw.cols, CV_32FC1);
    for (int v = 0; v < raw.rows; ++v)
      for (int u = 0; u < raw.cols; ++u) {
        // The ideal image's pixel (u, v) seen through the lens: the distorted image's pixel to sample.
        const Vec2 d = cam->pixel_from_normalized(cam->distorted_normalized_from_pixel(Vec2(u, v)));
        mx.at<float>(v, u) = static_cast<float>(d.x());
        my.at<float>(v, u) = static_cast<float>(d.y());
      }
    cv::remap(raw, img, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  }
  std::vector<cv::Point2f> c;
  if (!cv::findChessboardCornersSB(img, cv::Size(t.cols, t.rows), c, cv::CALIB_CB_ACCURACY | cv::CALIB_CB_NORMALIZE_IMAGE))
    return std::nullopt;
  std::vector<Vec2> px;
  for (const auto& p : c) px.emplace_back(p.x, p.y);
  if ((t.cols + t.rows) % 2 == 1 && t.cols > 1 && t.rows > 1) {
    // The outer square diagonally beyond corner 0 and the one beyond the last corner have opposite
    // colours on such a board: put the dark one at corner 0 in every view.
    const std::size_t n = px.size();
    const Vec2 first = px[0] - 0.5 * ((px[1] - px[0]) + (px[t.cols] - px[0]));
    const Vec2 last = px[n - 1] - 0.5 * ((px[n - 2] - px[n - 1]) + (px[n - 1 - t.cols] - px[n - 1]));
    if (sample(img, first) > sample(img, last)) std::reverse(px.begin(), px.end());
  }
  if (undistort)
    for (Vec2& p : px) p = cam->pixel_from_normalized(cam->distorted_normalized_from_pixel(p));
  return px;
}
}  // namespace

std::optional<std::vector<Vec2>> detect_chessboard(const std::string& image_path, const ChessboardTarget& t, const PinholeCamera* camera) {
  const cv::Mat img = cv::imread(image_path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw std::runtime_error("image " + image_path + ": cannot be read");
  return detect_chessboard(img, t, camera);
}

std::optional<std::vector<Vec2>> detect_chessboard(const GrayImage& image, const ChessboardTarget& t, const PinholeCamera* camera) {
  if (image.width < 1 || image.height < 1 || image.pixels.size() != static_cast<std::size_t>(image.width) * image.height)
    throw std::invalid_argument("detect_chessboard: an empty or inconsistent image");
  const cv::Mat img(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
  return detect_chessboard(img, t, camera);
}

namespace {

ChessboardTarget read_target(const YAML::Node& t, const std::string& path) {
  if (!t) fail(path, "target", "missing");
  if (!t["type"] || t["type"].as<std::string>() != "chessboard") fail(path, "target.type", "only chessboard is supported");
  ChessboardTarget target;
  target.cols = t["cols"].as<int>();
  target.rows = t["rows"].as<int>();
  target.square = t["square"].as<double>();
  if (target.cols < 2 || target.rows < 2 || !(target.square > 0) || !std::isfinite(target.square))
    fail(path, "target", "cols and rows must be >= 2 and square > 0");
  return target;
}

PinholeCamera read_camera(const YAML::Node& n, const std::string& path, const std::string& where) {
  PinholeCamera c;
  c.width = n["width"].as<int>();
  c.height = n["height"].as<int>();
  const auto K = numbers(n["K"], path, where + ".K", 9);
  const auto D = numbers(n["dist"], path, where + ".dist", 5);
  Mat3 Km;
  Km << K[0], K[1], K[2], K[3], K[4], K[5], K[6], K[7], K[8];
  try {
    c.intr = Intrinsics::from_K(Km);
    c.dist = {D[0], D[1], D[2], D[3], D[4]};
    c.validate();
  } catch (const std::invalid_argument& e) {
    fail(path, where, e.what());
  }
  return c;
}

// The station's robot pose: X_RF (16 numbers) or a KUKA frame (mm, deg).
Transform read_station_pose(const YAML::Node& s, const std::string& path, const std::string& where) {
  if (s["X_RF"]) {
    const auto m = numbers(s["X_RF"], path, where + " X_RF", 16);
    try {
      return transform_from_row_major(m.data(), "X_RF");
    } catch (const std::invalid_argument& e) {
      fail(path, where, e.what());
    }
  }
  if (!s["kuka"]) fail(path, where, "needs X_RF or kuka");
  const YAML::Node k = s["kuka"];
  const KukaFrame f{k["x"].as<double>(), k["y"].as<double>(), k["z"].as<double>(),
                    k["a"].as<double>(), k["b"].as<double>(), k["c"].as<double>()};
  for (double v : {f.x_mm, f.y_mm, f.z_mm, f.a_deg, f.b_deg, f.c_deg})
    if (!std::isfinite(v)) fail(path, where + " kuka", "value is not finite");
  return transform_from_kuka(f);
}

// The corners of each camera given as pixels.
void read_station_pixels(const YAML::Node& s, const CalibDataset& d, const std::string& path, const std::string& where,
                         CalibStation& cs) {
  if (!s["pixels"]) return;
  const std::size_t n_corners = static_cast<std::size_t>(d.target.cols * d.target.rows);
  for (const auto& kv : s["pixels"]) {
    const std::string cam = kv.first.as<std::string>();
    if (!d.cameras.count(cam)) fail(path, where, "pixels for unknown camera " + cam);
    if (!kv.second.IsSequence() || kv.second.size() != n_corners)
      fail(path, where + " camera " + cam,
           "expected " + std::to_string(n_corners) + " corners, got " + std::to_string(kv.second.size()));
    std::vector<Vec2> px;
    for (std::size_t k = 0; k < kv.second.size(); ++k) {
      const auto uv = numbers(kv.second[k], path, where + " camera " + cam + " corner " + std::to_string(k), 2);
      px.emplace_back(uv[0], uv[1]);
    }
    cs.pixels[cam] = px;
  }
}

// The corners of each camera found in its image (relative to the dataset's folder); given pixels win.
// `detected` gets the cameras whose corners came from an image (their order is aligned afterwards).
void read_station_images(const YAML::Node& s, const CalibDataset& d, const std::string& path, const std::string& where,
                         CalibStation& cs, std::set<std::string>& detected) {
  if (!s["images"]) return;
  const std::string dir = std::filesystem::path(path).parent_path().string();
  for (const auto& kv : s["images"]) {
    const std::string cam = kv.first.as<std::string>();
    if (!d.cameras.count(cam)) fail(path, where, "image for unknown camera " + cam);
    if (cs.pixels.count(cam)) continue;
    if (d.target.cols == d.target.rows)
      fail(path, where, "a square board's corners have no one order (it looks the same turned 90 deg): use cols != rows");
    const std::filesystem::path img = std::filesystem::path(dir) / kv.second.as<std::string>();
    std::optional<std::vector<Vec2>> px;
    try {
      px = detect_chessboard(img.string(), d.target, &d.cameras.at(cam));
    } catch (const std::runtime_error& e) {
      fail(path, where, cam + " " + img.string() + ": " + e.what());
    }
    if (px) {  // a camera that saw no board is absent
      cs.pixels[cam] = *px;
      detected.insert(cam);
    }
  }
}

}  // namespace

CalibDataset load_calib_dataset(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    fail(path, "", std::string("not valid YAML: ") + e.what());
  }
  CalibDataset d;
  try {
    if (!root["version"] || root["version"].as<int>() != 1) fail(path, "version", "must be 1");
    d.target = read_target(root["target"], path);
    const YAML::Node cams = root["cameras"];
    if (!cams || !cams.IsMap() || cams.size() == 0) fail(path, "cameras", "missing or empty");
    for (const auto& kv : cams) {
      const std::string name = kv.first.as<std::string>();
      d.cameras[name] = read_camera(kv.second, path, "cameras." + name);
    }
    const YAML::Node st = root["stations"];
    if (!st || !st.IsSequence()) fail(path, "stations", "missing");
    std::vector<std::set<std::string>> detected;  // per station, the cameras whose corners came from an image
    for (std::size_t i = 0; i < st.size(); ++i) {
      const std::string where = "station " + std::to_string(i);
      CalibStation cs;
      detected.emplace_back();
      cs.X_RF = read_station_pose(st[i], path, where);
      read_station_pixels(st[i], d, path, where, cs);
      read_station_images(st[i], d, path, where, cs, detected.back());
      d.stations.push_back(cs);
    }
    align_board_turns(d, detected);
  } catch (const YAML::Exception& e) {
    fail(path, "", std::string("malformed value: ") + e.what());
  }
  return d;
}

namespace {
// version, target and cameras, as the dataset format has them; the caller goes on with the stations.
void emit_rig(YAML::Emitter& out, const CalibDataset& d) {
  out.SetDoublePrecision(12);
  out << YAML::BeginMap << YAML::Key << "version" << YAML::Value << 1;
  out << YAML::Key << "target" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "type" << YAML::Value
      << "chessboard" << YAML::Key << "cols" << YAML::Value << d.target.cols << YAML::Key << "rows" << YAML::Value
      << d.target.rows << YAML::Key << "square" << YAML::Value << d.target.square << YAML::EndMap;
  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginMap;
  for (const auto& [name, c] : d.cameras) {
    const Mat3 K = c.intr.K();
    out << YAML::Key << name << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "width" << YAML::Value
        << c.width << YAML::Key << "height" << YAML::Value << c.height << YAML::Key << "K" << YAML::Value
        << std::vector<double>{K(0, 0), K(0, 1), K(0, 2), 0, K(1, 1), K(1, 2), 0, 0, 1} << YAML::Key << "dist"
        << YAML::Value << std::vector<double>{c.dist.k1, c.dist.k2, c.dist.p1, c.dist.p2, c.dist.k3} << YAML::EndMap;
  }
  out << YAML::EndMap;
}

void write_file(const YAML::Emitter& out, const std::string& path, const char* what) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(std::string(what) + " " + path + ": cannot write");
  f << out.c_str() << "\n";
}
}  // namespace

void save_calib_dataset(const CalibDataset& d, const std::string& path) {
  YAML::Emitter out;
  emit_rig(out, d);
  out << YAML::Key << "stations" << YAML::Value << YAML::BeginSeq;
  for (const CalibStation& s : d.stations) {
    out << YAML::BeginMap << YAML::Key << "X_RF" << YAML::Value << YAML::Flow << row_major(s.X_RF);
    out << YAML::Key << "pixels" << YAML::Value << YAML::BeginMap;
    for (const auto& [cam, px] : s.pixels) {
      out << YAML::Key << cam << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (const Vec2& p : px) out << YAML::Flow << std::vector<double>{p.x(), p.y()};
      out << YAML::EndSeq;
    }
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  write_file(out, path, "dataset");
}

void save_calib_plan(const CalibDataset& d, const std::string& path, const std::string& image_prefix) {
  YAML::Emitter out;
  emit_rig(out, d);
  out << YAML::Key << "stations" << YAML::Value << YAML::BeginSeq;
  for (std::size_t i = 0; i < d.stations.size(); ++i) {
    const KukaFrame k = kuka_from_transform(d.stations[i].X_RF);
    out << YAML::BeginMap << YAML::Key << "kuka" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out.SetDoublePrecision(10);
    for (const auto& [key, v] : {std::pair{"x", k.x_mm}, {"y", k.y_mm}, {"z", k.z_mm}, {"a", k.a_deg}, {"b", k.b_deg}, {"c", k.c_deg}})
      out << YAML::Key << key << YAML::Value << v;
    out.SetDoublePrecision(12);
    out << YAML::EndMap << YAML::Key << "images" << YAML::Value << YAML::Flow << YAML::BeginMap;
    char file[64];
    for (const auto& [cam, c] : d.cameras) {
      std::string lower = cam;
      for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      std::snprintf(file, sizeof file, "images/%s%s_%03zu.png", image_prefix.c_str(), lower.c_str(), i + 1);
      out << YAML::Key << cam << YAML::Value << file;
    }
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  write_file(out, path, "plan");
}

}  // namespace vgrip
