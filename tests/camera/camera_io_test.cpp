#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>

#include "vgrip/camera/camera_io.hpp"

using namespace vgrip;

namespace {
std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("vgrip_camera_io_" + name)).string();
}

PinholeCamera sample() {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.intr = {2160.25, 2158.5, 0.75, 321.125, 239.875};
  c.dist = {-0.21, 0.15, 1e-3, -5e-4, 0.02};
  return c;
}

void same(const PinholeCamera& a, const PinholeCamera& b) {
  CHECK(a.width == b.width);
  CHECK(a.height == b.height);
  CHECK((a.intr.K() - b.intr.K()).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(a.dist.k1 == Approx(b.dist.k1).epsilon(1e-15));
  CHECK(a.dist.p2 == Approx(b.dist.p2).epsilon(1e-15));
  CHECK(a.dist.k3 == Approx(b.dist.k3).epsilon(1e-15));
}
}  // namespace

TEST_CASE("OpenCV FileStorage camera files round trip and are readable by OpenCV", "[camera]") {
  const std::string p = temp_path("cv.yaml");
  save_camera_opencv(sample(), p);
  same(load_camera_opencv(p), sample());
  same(load_camera(p), sample());
  cv::FileStorage fs(p, cv::FileStorage::READ);
  cv::Mat K;
  fs["camera_matrix"] >> K;
  CHECK(K.at<double>(0, 1) == 0.75);
  std::remove(p.c_str());
}

TEST_CASE("ROS camera_info files round trip", "[camera]") {
  const std::string p = temp_path("ros.yaml");
  save_camera_ros(sample(), p, "c1");
  same(load_camera_ros(p), sample());
  same(load_camera(p), sample());
  std::remove(p.c_str());
}

TEST_CASE("camera files written by hand in both formats are read", "[camera]") {
  const std::string ros = temp_path("hand_ros.yaml");
  std::ofstream(ros) << "image_width: 640\nimage_height: 480\ncamera_name: left\n"
                        "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [2160, 0, 320, 0, 2160, 240, 0, 0, 1]\n"
                        "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
                        "  data: [-0.1, 0.01, 0, 0, 0]\n";
  const PinholeCamera a = load_camera(ros);
  CHECK(a.intr.fx == 2160);
  CHECK(a.dist.k1 == -0.1);
  const std::string cvf = temp_path("hand_cv.yaml");
  std::ofstream(cvf) << "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
                        "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 2000., 0., 330., 0., 2001., 250., 0., 0., 1. ]\n"
                        "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
                        "   data: [ 0.1, 0., 0., 0., 0. ]\n";
  const PinholeCamera b = load_camera(cvf);
  CHECK(b.intr.fy == 2001);
  CHECK(b.dist.k1 == 0.1);
  std::remove(ros.c_str());
  std::remove(cvf.c_str());
}

TEST_CASE("bad camera files give errors that name the file and the problem", "[camera]") {
  const std::string p = temp_path("bad.yaml");
  std::ofstream(p) << "image_width: 640\nimage_height: 480\ndistortion_model: plumb_bob\n";
  CHECK_THROWS_WITH(load_camera(p), Catch::Contains(p) && Catch::Contains("camera_matrix"));
  std::ofstream(p) << "image_width: 640\nimage_height: 480\ndistortion_model: equidistant\n"
                      "camera_matrix: {data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n";
  CHECK_THROWS_WITH(load_camera(p), Catch::Contains("equidistant"));
  std::ofstream(p) << "image_width: 640\nimage_height: 480\ndistortion_model: plumb_bob\n"
                      "camera_matrix: {data: [1, 0, 0, 0, 1, 0]}\n";
  CHECK_THROWS_WITH(load_camera(p), Catch::Contains("9 numbers"));
  CHECK_THROWS_AS(load_camera(temp_path("does_not_exist.yaml")), std::runtime_error);
  std::remove(p.c_str());
}
