// Renders views of a ChArUco board (12x9 inner corners of 30 mm, 22 mm markers, DICT_6X6_250, OpenCV's
// own drawing) through two pinhole cameras 80 mm apart, for `vgrip calibrate camera|stereo --pattern
// charuco` to calibrate; then checks what they wrote against the cameras that rendered the views.
//   render_charuco --out DIR              DIR/c1/*.png, DIR/c2/*.png (the n-th of each: one shot)
//   render_charuco --check CAMERA.yaml    fx, fy within 0.5 %, cx, cy within 2 px of camera 1's
//   render_charuco --check-stereo DIR     DIR/camera2.yaml as camera 2, DIR/stereo.yaml's X_C1C2 within 1 mm
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "vgrip/camera/camera_io.hpp"

namespace {

constexpr double kSquare = 0.03, kMarker = 0.022, kPpm = 48 / kSquare;
constexpr double kBaseline = 0.08;
const double kF[2] = {600, 590}, kCx[2] = {320, 316}, kCy[2] = {240, 243};

// The board's pose in camera 1 for view i: 0.45-0.72 m away, tilted up to about 20 deg, part of it
// out of the image in some views.
cv::Mat view_pose(int i, cv::Mat& t) {
  cv::Mat R;
  cv::Rodrigues(cv::Vec3d(0.35 * std::sin(i * 1.3), 0.35 * std::cos(i * 0.7), 0.1 * i), R);
  t = (cv::Mat_<double>(3, 1) << -0.195 + 0.01 * i - (i % 3 == 1 ? 0.08 : 0.0), -0.15, 0.45 + 0.03 * i);
  return R;
}

cv::Mat render(const cv::Mat& tex, int cam, const cv::Mat& R, const cv::Mat& t) {
  cv::Mat H(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    H.at<double>(r, 0) = R.at<double>(r, 0);
    H.at<double>(r, 1) = R.at<double>(r, 1);
    H.at<double>(r, 2) = t.at<double>(r) - (cam == 1 && r == 0 ? kBaseline : 0.0);  // camera 2 sits +80 mm along x
  }
  const cv::Mat K = (cv::Mat_<double>(3, 3) << kF[cam], 0, kCx[cam], 0, kF[cam], kCy[cam], 0, 0, 1);
  // Board metres to the drawing's pixel centres (edges at whole pixels).
  const cv::Mat M = (cv::Mat_<double>(3, 3) << 1 / kPpm, 0, 0.5 / kPpm, 0, 1 / kPpm, 0.5 / kPpm, 0, 0, 1);
  cv::Mat img;
  cv::warpPerspective(tex, img, K * H * M, cv::Size(640, 480), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  return img;
}

bool near(const char* what, double got, double want, double tol) {
  const bool ok = std::abs(got - want) <= tol;
  std::printf("%s %.4f (rendered with %.4f, tolerance %.4f)%s\n", what, got, want, tol, ok ? "" : "  FAIL");
  return ok;
}

bool check_camera(const std::string& path, int cam) {
  const vgrip::PinholeCamera c = vgrip::load_camera(path);
  bool ok = near("fx", c.intr.fx, kF[cam], 0.005 * kF[cam]);
  ok = near("fy", c.intr.fy, kF[cam], 0.005 * kF[cam]) && ok;
  ok = near("cx", c.intr.cx, kCx[cam], 2.0) && ok;
  return near("cy", c.intr.cy, kCy[cam], 2.0) && ok;
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  const std::string mode = argc == 3 ? argv[1] : "";
  if (mode == "--out") {
    const auto cb = cv::aruco::CharucoBoard::create(13, 10, static_cast<float>(kSquare), static_cast<float>(kMarker),
                                                    cv::aruco::getPredefinedDictionary(cv::aruco::DICT_6X6_250));
    cv::Mat tex;
    cb->draw(cv::Size(13 * 48, 10 * 48), tex, 0, 1);
    for (int cam = 0; cam < 2; ++cam) fs::create_directories(fs::path(argv[2]) / ("c" + std::to_string(cam + 1)));
    for (int i = 0; i < 12; ++i) {
      cv::Mat t;
      const cv::Mat R = view_pose(i, t);
      for (int cam = 0; cam < 2; ++cam)
        cv::imwrite((fs::path(argv[2]) / ("c" + std::to_string(cam + 1)) / ("v" + std::to_string(10 + i) + ".png")).string(),
                    render(tex, cam, R, t));
    }
    return 0;
  }
  if (mode == "--check") {
    const bool ok = check_camera(argv[2], 0);
    if (ok) std::printf("CHARUCO-OK\n");
    return ok ? 0 : 1;
  }
  if (mode == "--check-stereo") {
    bool ok = check_camera((fs::path(argv[2]) / "camera2.yaml").string(), 1);
    const YAML::Node s = YAML::LoadFile((fs::path(argv[2]) / "stereo.yaml").string());
    const YAML::Node X = s["X_C1C2"];
    ok = near("X_C1C2 x (m)", X[3].as<double>(), kBaseline, 0.001) && ok;
    ok = near("X_C1C2 y (m)", X[7].as<double>(), 0.0, 0.001) && ok;
    ok = near("X_C1C2 z (m)", X[11].as<double>(), 0.0, 0.001) && ok;
    ok = near("X_C1C2 R00", X[0].as<double>(), 1.0, 1e-5) && ok;
    if (ok) std::printf("CHARUCO-STEREO-OK\n");
    return ok ? 0 : 1;
  }
  std::fprintf(stderr, "usage: render_charuco --out DIR | --check CAMERA.yaml | --check-stereo DIR\n");
  return 2;
}
