#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "vgrip/calib/intrinsics.hpp"
#include "vgrip/calib/synth.hpp"
#include "vgrip/geometry/rotation.hpp"

using namespace vgrip;

namespace {
constexpr double kDeg = M_PI / 180.0;

PinholeCamera true_camera() {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.intr = {610.0, 604.0, 0.0, 322.5, 236.0};
  c.dist = {-0.21, 0.08, 0.0012, -0.0008, -0.01};
  return c;
}

std::vector<std::vector<Vec2>> synth_views(const PinholeCamera& cam, const ChessboardTarget& b, int n, double noise_px,
                                           unsigned seed, std::vector<Transform>* X_CT = nullptr) {
  SynthViewsOptions o;
  o.views = n;
  o.noise_px = noise_px;
  o.seed = seed;
  SynthViews v = make_synth_views(cam, b, o);
  if (X_CT) *X_CT = v.X_CT;
  return v.pixels;
}

struct CvCalib {
  cv::Mat K, D;
  double rms;
};
CvCalib cv_calibrate(const ChessboardTarget& b, const std::vector<std::vector<Vec2>>& views, int w, int h) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const auto& v : views) {
    obj.emplace_back();
    img.emplace_back();
    for (std::size_t j = 0; j < v.size(); ++j) {
      const Vec3 p = b.corners()[j];
      obj.back().emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
      img.back().emplace_back(static_cast<float>(v[j].x()), static_cast<float>(v[j].y()));
    }
  }
  CvCalib c;
  std::vector<cv::Mat> rv, tv;
  c.rms = cv::calibrateCamera(obj, img, cv::Size(w, h), c.K, c.D, rv, tv);
  return c;
}
}  // namespace

TEST_CASE("camera calibration recovers a distorting camera from noisy synthetic views, as cv::calibrateCamera does",
          "[calib]") {
  const PinholeCamera truth = true_camera();
  const ChessboardTarget board{9, 6, 0.025};
  double f_err = 0, c_err = 0, f_cv = 0, c_cv = 0;
  const int trials = 5;
  for (int t = 0; t < trials; ++t) {
    const auto views = synth_views(truth, board, 15, 0.5, 100 + t);
    const IntrinsicsResult r = calibrate_intrinsics(board, truth.width, truth.height, views);
    REQUIRE(r.ok());
    const CvCalib cv = cv_calibrate(board, views, truth.width, truth.height);
    INFO("trial " << t << ": fx " << r.camera.intr.fx << " (cv " << cv.K.at<double>(0, 0) << "), cx " << r.camera.intr.cx
                  << ", rms " << r.rms_px << " (cv " << cv.rms << ")");
    CHECK(r.rms_px == Approx(cv.rms).epsilon(0.02));  // the same least-squares problem
    CHECK(r.rms_px == Approx(0.5 * std::sqrt(2.0)).epsilon(0.1));
    CHECK(r.view_rms_px.size() == 15);
    CHECK(r.outliers.empty());
    CHECK(std::abs(r.camera.intr.fx - truth.intr.fx) / truth.intr.fx < 0.01);
    CHECK(std::abs(r.camera.intr.cx - truth.intr.cx) < 8.0);  // weakly seen at 640 px: 0.3-4.9 px in these trials, as cv
    CHECK(r.camera.intr.skew == 0);
    // The stated standard deviations are about the errors seen.
    CHECK(r.stddev[0] > 0);
    CHECK(std::abs(r.camera.intr.fx - truth.intr.fx) < 5 * r.stddev[0]);
    CHECK(std::abs(r.camera.intr.cy - truth.intr.cy) < 5 * r.stddev[4]);
    CHECK(r.stddev[2] == 0);
    f_err += std::abs(r.camera.intr.fx - truth.intr.fx) + std::abs(r.camera.intr.fy - truth.intr.fy);
    c_err += std::abs(r.camera.intr.cx - truth.intr.cx) + std::abs(r.camera.intr.cy - truth.intr.cy);
    f_cv += std::abs(cv.K.at<double>(0, 0) - truth.intr.fx) + std::abs(cv.K.at<double>(1, 1) - truth.intr.fy);
    c_cv += std::abs(cv.K.at<double>(0, 2) - truth.intr.cx) + std::abs(cv.K.at<double>(1, 2) - truth.intr.cy);
  }
  INFO("mean focal error " << f_err / (2 * trials) << " px (cv " << f_cv / (2 * trials) << "), principal point " << c_err / (2 * trials)
                           << " px (cv " << c_cv / (2 * trials) << ")");
  CHECK(f_err < 1.1 * f_cv);
  CHECK(c_err < 1.1 * c_cv);
}

TEST_CASE("camera calibration: skew and k3 as asked, exact data exactly, a view with moved corners named and resisted",
          "[calib]") {
  PinholeCamera truth = true_camera();
  truth.intr.skew = 1.5;
  const ChessboardTarget board{9, 6, 0.025};
  std::vector<Transform> X;
  auto views = synth_views(truth, board, 12, 0.0, 7, &X);
  IntrinsicsOptions o;
  o.skew = true;
  const IntrinsicsResult exact = calibrate_intrinsics(board, truth.width, truth.height, views, o);
  REQUIRE(exact.ok());
  CHECK(exact.rms_px < 1e-6);
  CHECK(exact.camera.intr.skew == Approx(1.5).margin(1e-4));
  CHECK(exact.camera.intr.fx == Approx(truth.intr.fx).epsilon(1e-7));
  CHECK(exact.camera.dist.k3 == Approx(truth.dist.k3).margin(1e-5));
  CHECK(exact.X_CT[3].isApprox(X[3], 1e-6));
  IntrinsicsOptions no_k3;
  no_k3.fix_k3 = true;
  const IntrinsicsResult f = calibrate_intrinsics(board, truth.width, truth.height, views, no_k3);
  REQUIRE(f.ok());
  CHECK(f.camera.dist.k3 == 0);
  CHECK(f.camera.intr.skew == 0);
  CHECK(f.stddev[9] == 0);

  // 0.5 px noise, then 5 % of one view's corners moved by 5 px.
  truth.intr.skew = 0;
  views = synth_views(truth, board, 15, 0.5, 11);
  const IntrinsicsResult clean = calibrate_intrinsics(board, truth.width, truth.height, views);
  auto bad = views;
  for (std::size_t j = 0; j < bad[4].size(); j += 20) bad[4][j] += Vec2(5.0 * std::cos(j), 5.0 * std::sin(j));
  const IntrinsicsResult robust = calibrate_intrinsics(board, truth.width, truth.height, bad);
  IntrinsicsOptions plain;
  plain.huber_px = 0;
  const IntrinsicsResult ls = calibrate_intrinsics(board, truth.width, truth.height, bad, plain);
  REQUIRE(clean.ok());
  REQUIRE(robust.ok());
  REQUIRE(ls.ok());
  const auto err = [&](const IntrinsicsResult& r) {
    return std::abs(r.camera.intr.fx - truth.intr.fx) + std::abs(r.camera.intr.fy - truth.intr.fy) +
           std::abs(r.camera.intr.cx - truth.intr.cx) + std::abs(r.camera.intr.cy - truth.intr.cy);
  };
  INFO("error sum fx fy cx cy: clean " << err(clean) << ", moved corners robust " << err(robust) << ", plain " << err(ls));
  CHECK(err(robust) < 1.5 * err(clean) + 0.3);

  // A view whose every corner is 3 px off (a board that moved during the exposure) is named.
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 3.0);
  auto blurred = views;
  for (Vec2& p : blurred[6]) p += Vec2(g(rng), g(rng));
  const IntrinsicsResult named = calibrate_intrinsics(board, truth.width, truth.height, blurred);
  REQUIRE(named.ok());
  INFO("view 7 RMS " << named.view_rms_px[6] << " px");
  REQUIRE(named.outliers.size() == 1);
  CHECK(named.outliers[0] == 6);
  CHECK(clean.outliers.empty());
}

TEST_CASE("camera calibration refuses too few views, a short view and a corner that is not finite", "[calib]") {
  const PinholeCamera truth = true_camera();
  const ChessboardTarget board{9, 6, 0.025};
  auto views = synth_views(truth, board, 4, 0.3, 3);
  CHECK(calibrate_intrinsics(board, 640, 480, {views[0], views[1]}).status == CalibStatus::InsufficientData);
  auto short_view = views;
  short_view[2].pop_back();
  const IntrinsicsResult s = calibrate_intrinsics(board, 640, 480, short_view);
  CHECK(s.status == CalibStatus::InvalidInput);
  CHECK(s.message.find("view 3") == 0);
  auto nan = views;
  nan[1][7].x() = NAN;
  CHECK(calibrate_intrinsics(board, 640, 480, nan).status == CalibStatus::InvalidInput);
  CHECK(calibrate_intrinsics(board, 0, 480, views).status == CalibStatus::InvalidOptions);
}

TEST_CASE("board images: a folder or a glob, images of two sizes and a board found nowhere refused by name", "[calib]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "vgrip_intrinsics_images";
  fs::remove_all(dir);
  fs::create_directories(dir);
  cv::imwrite((dir / "a.png").string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  cv::imwrite((dir / "b.png").string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(90)));
  const ChessboardTarget board{9, 6, 0.025};
  CHECK(image_files(dir.string()).size() == 2);
  CHECK(image_files((dir / "*.png").string()).size() == 2);
  CHECK_THROWS_WITH(image_files((dir / "*.jpg").string()), Catch::Contains("no image file matches"));
  CHECK_THROWS_WITH(detect_board_views(image_files(dir.string()), board), Catch::Contains("is in none of the 2 images"));
  cv::imwrite((dir / "c.png").string(), cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)));
  CHECK_THROWS_WITH(detect_board_views(image_files(dir.string()), board), Catch::Contains("c.png: 320x240, but"));
  fs::remove_all(dir);
}

TEST_CASE("the real Franka images: the intrinsics next to cv::calibrateCamera's and the K the dataset ships", "[calib]") {
  const std::string dir = std::string(VGRIP_SHARED_DIR) + "/datasets/visp-franka-eih/images";
  if (!std::filesystem::exists(dir)) {
    WARN("SKIPPED: the Franka images are not at " << dir);
    return;
  }
  const ChessboardTarget board{9, 6, 0.0236};
  const BoardViews bv = detect_board_views(image_files(dir), board);
  REQUIRE(bv.views.size() == 8);
  CHECK(bv.width == 640);
  IntrinsicsOptions o;
  o.fix_k3 = true;  // 8 views do not hold k3 (free, it goes to -5.4 with k2 1.5)
  const IntrinsicsResult r = calibrate_intrinsics(board, bv.width, bv.height, bv.views, o);
  REQUIRE(r.ok());
  const CvCalib cv = cv_calibrate(board, bv.views, bv.width, bv.height);
  INFO("vgrip fx " << r.camera.intr.fx << " fy " << r.camera.intr.fy << " cx " << r.camera.intr.cx << " cy " << r.camera.intr.cy
                   << " rms " << r.rms_px << "; cv (k3 free) fx " << cv.K.at<double>(0, 0) << " cx " << cv.K.at<double>(0, 2)
                   << " rms " << cv.rms);
  CHECK(r.rms_px < 0.4);  // measured 0.309 px
  CHECK(r.outliers.empty());
  // ViSP ships fx 607.59, fy 607.57, cx 323.46, cy 243.26 for this camera (no distortion).
  CHECK(std::abs(r.camera.intr.fx - 607.59) / 607.59 < 0.02);
  CHECK(std::abs(r.camera.intr.cx - 323.46) < 5);
  CHECK(std::abs(r.camera.intr.cy - 243.26) < 5);
  IntrinsicsOptions free_k3;
  const IntrinsicsResult f = calibrate_intrinsics(board, bv.width, bv.height, bv.views, free_k3);
  REQUIRE(f.ok());
  CHECK(f.rms_px == Approx(cv.rms).epsilon(0.02));  // the same model as cv's default
  CHECK(f.camera.intr.fx == Approx(cv.K.at<double>(0, 0)).margin(1.0));
  CHECK(f.camera.intr.cx == Approx(cv.K.at<double>(0, 2)).margin(1.0));
  CHECK(f.camera.intr.cy == Approx(cv.K.at<double>(1, 2)).margin(1.0));
}
