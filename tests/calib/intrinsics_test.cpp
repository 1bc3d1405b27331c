#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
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

// The stereo tests' camera 2, and where it sits in camera 1.
PinholeCamera second_camera() {
  PinholeCamera c = true_camera();
  c.intr = {598.0, 601.0, 0.0, 315.0, 244.0};
  c.dist = {-0.18, 0.05, -0.0006, 0.0009, 0.0};
  return c;
}
Transform true_X_C1C2() { return make_transform(rotation_exp(Vec3(0.01, -0.12, 0.015)), Vec3(0.11, 0.004, 0.006)); }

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
// cv::calibrateCamera on the same corners: views of the board's points (partial ones too).
CvCalib cv_calibrate(const std::vector<Vec3>& points, const std::vector<BoardView>& views, int w, int h) {
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  for (const BoardView& v : views) {
    obj.emplace_back();
    img.emplace_back();
    for (std::size_t j = 0; j < v.ids.size(); ++j) {
      const Vec3& p = points[v.ids[j]];
      obj.back().emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
      img.back().emplace_back(static_cast<float>(v.px[j].x()), static_cast<float>(v.px[j].y()));
    }
  }
  CvCalib c;
  std::vector<cv::Mat> rv, tv;
  c.rms = cv::calibrateCamera(obj, img, cv::Size(w, h), c.K, c.D, rv, tv);
  return c;
}
CvCalib cv_calibrate(const ChessboardTarget& b, const std::vector<std::vector<Vec2>>& views, int w, int h) {
  std::vector<BoardView> whole;
  for (const auto& v : views) whole.push_back(whole_view(v));
  return cv_calibrate(b.corners(), whole, w, h);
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
  std::vector<std::vector<Vec2>> px;  // a chessboard is found whole
  for (const BoardView& v : bv.views) px.push_back(v.px);
  IntrinsicsOptions o;
  o.fix_k3 = true;  // 8 views do not hold k3 (free, it goes to -5.4 with k2 1.5)
  const IntrinsicsResult r = calibrate_intrinsics(board, bv.width, bv.height, px, o);
  REQUIRE(r.ok());
  const CvCalib cv = cv_calibrate(board, px, bv.width, bv.height);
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
  const IntrinsicsResult f = calibrate_intrinsics(board, bv.width, bv.height, px, free_k3);
  REQUIRE(f.ok());
  CHECK(f.rms_px == Approx(cv.rms).epsilon(0.02));  // the same model as cv's default
  CHECK(f.camera.intr.fx == Approx(cv.K.at<double>(0, 0)).margin(1.0));
  CHECK(f.camera.intr.cx == Approx(cv.K.at<double>(0, 2)).margin(1.0));
  CHECK(f.camera.intr.cy == Approx(cv.K.at<double>(1, 2)).margin(1.0));
}

TEST_CASE("stereo calibration: both cameras and X_C1C2 from synchronised pairs, next to cv::stereoCalibrate", "[calib]") {
  const PinholeCamera c1 = true_camera();
  const PinholeCamera c2 = second_camera();
  const Transform X_C1C2 = true_X_C1C2();
  const ChessboardTarget board{9, 6, 0.025};
  double sum_deg = 0, sum_mm = 0, cv_sum_deg = 0, cv_sum_mm = 0;
  for (unsigned seed : {21u, 22u, 23u, 24u}) {
    SynthViewsOptions so;
    so.views = 16;
    so.distance = 0.4;
    so.seed = seed;
    const SynthViews v = make_synth_views(c1, board, so);
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0, 0.5);
    std::vector<std::optional<std::vector<Vec2>>> v1, v2;
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> i1, i2;
    for (std::size_t i = 0; i < v.pixels.size(); ++i) {
      v1.push_back(v.pixels[i]);
      std::vector<Vec2> px;
      for (const Vec3& p : board.corners()) {
        const auto q = c2.project(X_C1C2.inverse() * v.X_CT[i] * p);
        if (!q || q->x() < 5 || q->y() < 5 || q->x() > 635 || q->y() > 475) break;
        px.push_back(*q + Vec2(g(rng), g(rng)));
      }
      if (px.size() != board.corners().size()) {
        v2.push_back(std::nullopt);
        continue;
      }
      v2.push_back(px);
      obj.emplace_back();
      i1.emplace_back();
      i2.emplace_back();
      for (std::size_t j = 0; j < px.size(); ++j) {
        const Vec3 p = board.corners()[j];
        obj.back().emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
        i1.back().emplace_back(static_cast<float>(v.pixels[i][j].x()), static_cast<float>(v.pixels[i][j].y()));
        i2.back().emplace_back(static_cast<float>(px[j].x()), static_cast<float>(px[j].y()));
      }
    }
    const StereoResult r = calibrate_stereo(board, 640, 480, 640, 480, v1, v2);
    REQUIRE(r.ok());
    INFO(r.pairs << " pairs of " << v1.size() << "; rms " << r.rms_px);
    CHECK(r.pairs >= 8);
    CHECK(r.pairs == static_cast<int>(obj.size()));
    CHECK(r.view_rms1.size() == v1.size());
    CHECK(r.view_rms2.size() == static_cast<std::size_t>(r.pairs));
    CHECK(r.rms_px == Approx(0.5 * std::sqrt(2.0)).epsilon(0.1));
    const double deg = rotation_distance(r.X_C1C2.linear(), X_C1C2.linear()) / kDeg;
    const double mm = (r.X_C1C2.translation() - X_C1C2.translation()).norm() * 1e3;
    // OpenCV: each camera by calibrateCamera, then stereoCalibrate over the pairs from them.
    cv::Mat K1, D1, K2, D2, R, T, E, F;
    std::vector<cv::Mat> rv, tv;
    std::vector<std::vector<cv::Point3f>> obj1;
    std::vector<std::vector<cv::Point2f>> all1;
    for (const auto& p : v.pixels) {
      obj1.push_back(obj[0]);
      all1.emplace_back();
      for (const Vec2& q : p) all1.back().emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
    }
    cv::calibrateCamera(obj1, all1, cv::Size(640, 480), K1, D1, rv, tv);
    cv::calibrateCamera(obj, i2, cv::Size(640, 480), K2, D2, rv, tv);
    cv::stereoCalibrate(obj, i1, i2, K1, D1, K2, D2, cv::Size(640, 480), R, T, E, F, cv::CALIB_USE_INTRINSIC_GUESS);
    // cv gives X_C2C1 (p_C2 = R p_C1 + T).
    Transform X_C2C1 = Transform::Identity();
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) X_C2C1.linear()(a, b) = R.at<double>(a, b);
      X_C2C1.translation()[a] = T.at<double>(a);
    }
    const Transform cv_X = X_C2C1.inverse();
    const double cv_deg = rotation_distance(cv_X.linear(), X_C1C2.linear()) / kDeg;
    const double cv_mm = (cv_X.translation() - X_C1C2.translation()).norm() * 1e3;
    const double sd_deg = Vec3(r.X_C1C2_stddev[0], r.X_C1C2_stddev[1], r.X_C1C2_stddev[2]).norm() / kDeg;
    const double sd_mm = Vec3(r.X_C1C2_stddev[3], r.X_C1C2_stddev[4], r.X_C1C2_stddev[5]).norm() * 1e3;
    INFO("seed " << seed << ": X_C1C2 error " << deg << " deg " << mm << " mm (stddev " << sd_deg << " deg " << sd_mm
                 << " mm); cv " << cv_deg << " deg " << cv_mm << " mm");
    // The pair's rotation is weakly seen at 640 px and 0.5 px (stddev 0.2-0.3 deg per axis): the error
    // stays within what the stated deviations say.
    CHECK(deg < 3 * sd_deg);
    CHECK(mm < 3 * sd_mm);
    CHECK(std::abs(r.c2.intr.fx - c2.intr.fx) / c2.intr.fx < 0.01);
    sum_deg += deg, sum_mm += mm, cv_sum_deg += cv_deg, cv_sum_mm += cv_mm;
    if (seed != 21) continue;
    // Too few pairs: a message, not a rig.
    std::vector<std::optional<std::vector<Vec2>>> few = v2;
    int kept = 0;
    for (auto& p : few)
      if (p && ++kept > 2) p.reset();
    std::vector<std::optional<std::vector<Vec2>>> few1 = v1;
    const StereoResult f = calibrate_stereo(board, 640, 480, 640, 480, few1, few);
    CHECK(f.status != CalibStatus::Ok);
    INFO(f.message);
    CHECK_FALSE(f.message.empty());
  }
  INFO("mean over 4 seeds: vgrip " << sum_deg / 4 << " deg " << sum_mm / 4 << " mm, cv " << cv_sum_deg / 4 << " deg "
                                  << cv_sum_mm / 4 << " mm");  // measured 0.232 / 1.273 against 0.241 / 1.180
  CHECK(sum_deg < 1.2 * cv_sum_deg);
  CHECK(sum_mm < 1.2 * cv_sum_mm);
}

TEST_CASE("a hand-eye dataset whose image is not its camera's size is refused naming the station and the file", "[calib]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "vgrip_dataset_size";
  fs::remove_all(dir);
  fs::create_directories(dir / "images");
  cv::imwrite((dir / "images" / "small.png").string(), cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)));
  std::ofstream(dir / "dataset.yaml") << "version: 1\ntarget: {type: chessboard, cols: 9, rows: 6, square: 0.025}\n"
                                         "cameras:\n  C1: {width: 640, height: 480, K: [600, 0, 320, 0, 600, 240, 0, 0, 1], dist: [0, 0, 0, 0, 0]}\n"
                                         "stations:\n  - X_RF: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n    images: {C1: images/small.png}\n";
  CHECK_THROWS_WITH(load_calib_dataset((dir / "dataset.yaml").string()),
                    Catch::Contains("station") && Catch::Contains("small.png") && Catch::Contains("image is 320x240, the camera 640x480"));
  fs::remove_all(dir);
}

namespace {
// A circle grid seen by a pinhole camera, rendered by warping a drawn board (40 px per spacing) through
// the homography of the pose: black discs of 0.3 spacing radius on white, grey around the board.
cv::Mat render_circles(const CalibBoard& b, const PinholeCamera& cam, const Transform& X_CT) {
  const double ppm = 40.0 / b.spacing, margin = b.spacing;
  double w = 0, h = 0;
  for (const Vec3& p : b.points()) w = std::max(w, p.x()), h = std::max(h, p.y());
  cv::Mat tex((h + 2 * margin) * ppm, (w + 2 * margin) * ppm, CV_8UC1, cv::Scalar(255));
  for (const Vec3& p : b.points())
    cv::circle(tex, cv::Point2d((p.x() + margin) * ppm, (p.y() + margin) * ppm), static_cast<int>(0.3 * 40), cv::Scalar(0), cv::FILLED,
               cv::LINE_AA);
  Eigen::Matrix3d M;
  M << 1 / ppm, 0, -margin, 0, 1 / ppm, -margin, 0, 0, 1;
  Eigen::Matrix3d Rt;
  Rt.col(0) = X_CT.linear().col(0);
  Rt.col(1) = X_CT.linear().col(1);
  Rt.col(2) = X_CT.translation();
  const Eigen::Matrix3d H = cam.intr.K() * Rt * M;
  cv::Mat Hc(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Hc.at<double>(r, c) = H(r, c);
  cv::Mat img;
  cv::warpPerspective(tex, img, Hc, cv::Size(cam.width, cam.height), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  return img;
}
}  // namespace

TEST_CASE("circle grids, symmetric and asymmetric, on rendered images: found by vgrip calibrate camera's detector and calibrated",
          "[calib]") {
  namespace fs = std::filesystem;
  PinholeCamera cam = true_camera();
  cam.dist = {};  // the warp renders a pinhole
  for (const CalibBoard& board : {CalibBoard{BoardPattern::Circles, 7, 5, 0.03}, CalibBoard{BoardPattern::AsymmetricCircles, 4, 11, 0.02}}) {
    const fs::path dir = fs::temp_directory_path() / "vgrip_circles";
    fs::remove_all(dir);
    fs::create_directories(dir);
    double w = 0, h = 0;
    for (const Vec3& p : board.points()) w = std::max(w, p.x()), h = std::max(h, p.y());
    // Poses that keep a board of this extent (with a spacing around it) in the image.
    const ChessboardTarget extent{static_cast<int>(std::lround(w / board.spacing)) + 3, static_cast<int>(std::lround(h / board.spacing)) + 3,
                                  board.spacing};
    SynthViewsOptions so;
    so.views = 12;
    so.distance = 0.45;
    so.max_tilt_deg = 35;
    so.seed = 9;
    const SynthViews v = make_synth_views(cam, extent, so);
    const Transform shift = make_transform(Mat3::Identity(), Vec3(board.spacing, board.spacing, 0));  // the grid inside the extent
    for (std::size_t i = 0; i < v.X_CT.size(); ++i)
      cv::imwrite((dir / ("view_" + std::to_string(10 + i) + ".png")).string(), render_circles(board, cam, v.X_CT[i] * shift));
    const BoardViews bv = detect_board_views(image_files(dir.string()), board);
    INFO((board.pattern == BoardPattern::Circles ? "circles" : "asymmetric circles") << ": found in " << bv.views.size() << " of 12");
    CHECK(bv.views.size() >= 10);
    const IntrinsicsResult r = calibrate_intrinsics(board.points(), bv.width, bv.height, bv.views);
    REQUIRE(r.ok());
    INFO("fx " << r.camera.intr.fx << " fy " << r.camera.intr.fy << " cx " << r.camera.intr.cx << " cy " << r.camera.intr.cy << " rms "
               << r.rms_px);
    CHECK(r.rms_px < 0.3);
    CHECK(std::abs(r.camera.intr.fx - cam.intr.fx) / cam.intr.fx < 0.005);
    CHECK(std::abs(r.camera.intr.fy - cam.intr.fy) / cam.intr.fy < 0.005);
    CHECK(std::abs(r.camera.intr.cx - cam.intr.cx) < 3);
    CHECK(std::abs(r.camera.intr.cy - cam.intr.cy) < 3);
    CHECK(std::abs(r.camera.dist.k1) < 0.02);
    fs::remove_all(dir);
  }
}

namespace {
// The same board as OpenCV's: its drawing, and its corners.
cv::Ptr<cv::aruco::CharucoBoard> opencv_board(const CalibBoard& b) {
  return cv::aruco::CharucoBoard::create(b.cols + 1, b.rows + 1, static_cast<float>(b.spacing), static_cast<float>(b.marker),
                                         cv::aruco::getPredefinedDictionary(aruco_dictionary_from_string(b.dictionary)));
}

// A ChArUco board (OpenCV's own drawing, 48 px a square) seen by a camera with distortion: each pixel
// of a 2x supersampled image is undistorted, its ray met with the board's plane and the drawing read
// there; then 2x2 averaged. Grey outside the board.
cv::Mat render_charuco(const cv::Ptr<cv::aruco::CharucoBoard>& cb, const PinholeCamera& cam, const Transform& X_CT) {
  const cv::Size squares = cb->getChessboardSize();
  const double s = cb->getSquareLength(), ppm = 48.0 / s;
  cv::Mat tex;
  cb->draw(cv::Size(static_cast<int>(squares.width * 48), static_cast<int>(squares.height * 48)), tex, 0, 1);
  Eigen::Matrix3d Hn;  // board (X, Y, 1) to the ideal normalised image
  Hn.col(0) = X_CT.linear().col(0);
  Hn.col(1) = X_CT.linear().col(1);
  Hn.col(2) = X_CT.translation();
  const Eigen::Matrix3d Hinv = Hn.inverse();
  cv::Mat mx(2 * cam.height, 2 * cam.width, CV_32FC1), my(mx.size(), CV_32FC1);
  for (int r = 0; r < mx.rows; ++r)
    for (int c = 0; c < mx.cols; ++c) {
      float u = -1, v = -1;
      if (const auto xn = cam.undistort(Vec2((c + 0.5) / 2 - 0.5, (r + 0.5) / 2 - 0.5))) {
        const Vec3 b = Hinv * Vec3(xn->x(), xn->y(), 1.0);
        if (b.z() > 0) u = static_cast<float>(b.x() / b.z() * ppm - 0.5), v = static_cast<float>(b.y() / b.z() * ppm - 0.5);
      }
      mx.at<float>(r, c) = u;
      my.at<float>(r, c) = v;
    }
  cv::Mat big, img;
  cv::remap(tex, big, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  cv::resize(big, img, cv::Size(cam.width, cam.height), 0, 0, cv::INTER_AREA);
  return img;
}
}  // namespace

TEST_CASE("ChArUco: the board's points are OpenCV's corners, and a board its dictionary cannot fill or a bad marker side is refused",
          "[calib]") {
  const CalibBoard b{BoardPattern::Charuco, 12, 9, 0.03, 0.022, "5X5_100"};
  const auto cb = opencv_board(b);  // 13 x 10 squares
  const std::vector<Vec3> p = b.points();
  REQUIRE(p.size() == cb->chessboardCorners.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    INFO("corner " << i);
    CHECK((p[i] - Vec3(cb->chessboardCorners[i].x, cb->chessboardCorners[i].y, cb->chessboardCorners[i].z)).norm() < 1e-7);
  }
  CHECK(aruco_dictionary_from_string("DICT_6X6_250") == cv::aruco::DICT_6X6_250);
  CHECK_THROWS_WITH(aruco_dictionary_from_string("6X6"), Catch::Contains("unknown ArUco dictionary '6X6'") && Catch::Contains("7X7_1000"));
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "vgrip_charuco_bad";
  fs::create_directories(dir);
  cv::imwrite((dir / "a.png").string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  CalibBoard big = b;  // 17 x 12 squares: 102 markers
  big.cols = 16;
  big.rows = 11;
  CHECK_THROWS_WITH(detect_board_views(image_files(dir.string()), big), Catch::Contains("holds 102 markers") && Catch::Contains("only 100"));
  CalibBoard thin = b;
  thin.marker = 0.03;
  CHECK_THROWS_WITH(detect_board_views(image_files(dir.string()), thin), Catch::Contains("--marker"));
  CHECK_THROWS_WITH(detect_board_views(image_files(dir.string()), b), Catch::Contains("ChArUco board") && Catch::Contains("--dictionary"));
  fs::remove_all(dir);
}

TEST_CASE("ChArUco on rendered images through a distorting lens: corners found where the board is, partial views calibrated, as "
          "cv::calibrateCamera does on the same corners",
          "[calib]") {
  namespace fs = std::filesystem;
  const PinholeCamera cam = true_camera();
  const CalibBoard board{BoardPattern::Charuco, 12, 9, 0.03, 0.022, "6X6_250"};
  const auto cb = opencv_board(board);
  // Poses that keep a 6 x 4 square middle of the board in view: the rest of it (13 x 10 squares, 0.39 m
  // wide at 0.4 m) overhangs the image in most views.
  SynthViewsOptions so;
  so.views = 14;
  so.distance = 0.4;
  so.max_tilt_deg = 35;
  so.seed = 19;
  const SynthViews v = make_synth_views(cam, ChessboardTarget{7, 5, board.spacing}, so);
  const Transform shift = make_transform(Mat3::Identity(), Vec3(-3.5 * board.spacing, -2.5 * board.spacing, 0));
  const fs::path dir = fs::temp_directory_path() / "vgrip_charuco";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<Transform> X_CT;
  for (std::size_t i = 0; i < v.X_CT.size(); ++i) {
    X_CT.push_back(v.X_CT[i] * shift);
    cv::imwrite((dir / ("view_" + std::to_string(10 + i) + ".png")).string(), render_charuco(cb, cam, X_CT.back()));
  }
  const BoardViews bv = detect_board_views(image_files(dir.string()), board);
  INFO("found in " << bv.views.size() << " of " << X_CT.size());
  CHECK(bv.views.size() >= X_CT.size() - 1);
  // Every corner found lies where the camera sees that corner.
  const std::vector<Vec3> pts = board.points();
  std::vector<double> err;
  int partial = 0;
  for (std::size_t k = 0; k < bv.views.size(); ++k) {
    const BoardView& bvk = bv.views[k];
    if (bvk.ids.size() < pts.size()) ++partial;
    for (std::size_t j = 0; j < bvk.ids.size(); ++j) {
      const auto uv = cam.project(X_CT[bv.file_index[k]] * pts[bvk.ids[j]]);
      REQUIRE(uv);
      err.push_back((*uv - bvk.px[j]).norm());
    }
  }
  std::sort(err.begin(), err.end());
  INFO(err.size() << " corners in " << partial << " partial views: median " << err[err.size() / 2] << " px, 99 % "
                  << err[err.size() * 99 / 100] << " px, max " << err.back());
  CHECK(partial >= 8);
  CHECK(err[err.size() / 2] < 0.1);  // measured 0.047 px (OpenCV 4.6's own refinement alone: 0.5-1 px)
  CHECK(err[err.size() * 99 / 100] < 0.3);  // 0.14 px
  // Calibrated from those views; cv::calibrateCamera on the same corners is the peer.
  const IntrinsicsResult r = calibrate_intrinsics(pts, bv.width, bv.height, bv.views);
  REQUIRE(r.ok());
  const CvCalib cvc = cv_calibrate(pts, bv.views, bv.width, bv.height);
  const cv::Mat &K = cvc.K, &D = cvc.D;
  const double cv_rms = cvc.rms;
  const auto focal_err = [&](double fx, double fy) {
    return std::max(std::abs(fx - cam.intr.fx) / cam.intr.fx, std::abs(fy - cam.intr.fy) / cam.intr.fy);
  };
  const auto centre_err = [&](double cx, double cy) { return std::hypot(cx - cam.intr.cx, cy - cam.intr.cy); };
  const double f_v = focal_err(r.camera.intr.fx, r.camera.intr.fy), f_cv = focal_err(K.at<double>(0, 0), K.at<double>(1, 1));
  const double c_v = centre_err(r.camera.intr.cx, r.camera.intr.cy), c_cv = centre_err(K.at<double>(0, 2), K.at<double>(1, 2));
  INFO("vgrip: rms " << r.rms_px << " px, focal " << 100 * f_v << " %, centre " << c_v << " px, k1 " << r.camera.dist.k1 << "; cv: rms "
                     << cv_rms << ", focal " << 100 * f_cv << " %, centre " << c_cv << " px, k1 " << D.at<double>(0));
  CHECK(r.rms_px < 0.2);  // measured 0.061 px
  CHECK(r.view_rms_px.size() == bv.views.size());
  CHECK(f_v < 0.0005);  // 0.0065 %
  CHECK(c_v < 1.0);     // 0.25 px
  CHECK(std::abs(r.camera.dist.k1 - cam.dist.k1) < 0.01);
  CHECK(f_v <= 1.2 * f_cv + 1e-4);
  CHECK(c_v <= 1.2 * c_cv + 0.1);
  fs::remove_all(dir);
}

TEST_CASE("views of part of a board: short views, unknown and doubled ids refused by name", "[calib]") {
  const ChessboardTarget board{9, 6, 0.025};
  const std::vector<Vec3> pts = board.corners();
  std::vector<BoardView> views;
  for (const auto& px : synth_views(true_camera(), board, 4, 0.0, 3)) views.push_back(whole_view(px));
  CHECK(calibrate_intrinsics(pts, 640, 480, views).ok());
  std::vector<BoardView> bad = views;
  bad[1].ids.resize(5);
  bad[1].px.resize(5);
  IntrinsicsResult r = calibrate_intrinsics(pts, 640, 480, bad);
  CHECK(r.status == CalibStatus::InvalidInput);
  CHECK_THAT(r.message, Catch::Contains("view 2: 5 points") && Catch::Contains("needs 6"));
  bad = views;
  bad[2].ids[3] = 54;
  r = calibrate_intrinsics(pts, 640, 480, bad);
  CHECK_THAT(r.message, Catch::Contains("view 3: point id 54 is not on the board"));
  bad = views;
  bad[0].ids[7] = bad[0].ids[8];
  r = calibrate_intrinsics(pts, 640, 480, bad);
  CHECK_THAT(r.message, Catch::Contains("view 1: point id 8 twice"));
  bad = views;
  bad[3].ids.pop_back();
  r = calibrate_intrinsics(pts, 640, 480, bad);
  CHECK_THAT(r.message, Catch::Contains("view 4: 54 points but 53 ids"));
}

TEST_CASE("ChArUco stereo: both cameras' partial views of rendered shots give the pair's X_C1C2", "[calib]") {
  namespace fs = std::filesystem;
  const PinholeCamera c1 = true_camera();
  const PinholeCamera c2 = second_camera();
  const Transform X_C1C2 = true_X_C1C2();
  const CalibBoard board{BoardPattern::Charuco, 12, 9, 0.03, 0.022, "6X6_250"};
  const auto cb = opencv_board(board);
  SynthViewsOptions so;
  so.views = 12;
  so.distance = 0.45;
  so.max_tilt_deg = 30;
  so.seed = 23;
  const SynthViews v = make_synth_views(c1, ChessboardTarget{7, 5, board.spacing}, so);
  // The board's middle 0.055 m towards camera 2, so both see most of it.
  const Transform shift = make_transform(Mat3::Identity(), Vec3(-3.5 * board.spacing + 0.055, -2.5 * board.spacing, 0));
  const fs::path dir = fs::temp_directory_path() / "vgrip_charuco_stereo";
  fs::remove_all(dir);
  fs::create_directories(dir / "c1");
  fs::create_directories(dir / "c2");
  for (std::size_t i = 0; i < v.X_CT.size(); ++i) {
    const std::string name = "shot_" + std::to_string(10 + i) + ".png";
    cv::imwrite((dir / "c1" / name).string(), render_charuco(cb, c1, v.X_CT[i] * shift));
    cv::imwrite((dir / "c2" / name).string(), render_charuco(cb, c2, X_C1C2.inverse() * v.X_CT[i] * shift));
  }
  const BoardViews b1 = detect_board_views(image_files((dir / "c1").string()), board);
  const BoardViews b2 = detect_board_views(image_files((dir / "c2").string()), board);
  std::vector<std::optional<BoardView>> v1(v.X_CT.size()), v2(v.X_CT.size());
  int partial = 0;
  for (std::size_t i = 0; i < b1.views.size(); ++i) v1[b1.file_index[i]] = b1.views[i], partial += b1.views[i].ids.size() < 108;
  for (std::size_t i = 0; i < b2.views.size(); ++i) v2[b2.file_index[i]] = b2.views[i], partial += b2.views[i].ids.size() < 108;
  const StereoResult r = calibrate_stereo(board.points(), 640, 480, 640, 480, v1, v2);
  REQUIRE(r.ok());
  const double deg = rotation_distance(r.X_C1C2.linear(), X_C1C2.linear()) / kDeg;
  const double mm = (r.X_C1C2.translation() - X_C1C2.translation()).norm() * 1e3;
  INFO(b1.views.size() << " and " << b2.views.size() << " views, " << partial << " partial, " << r.pairs << " pairs: rms " << r.rms_px
                       << " px, X_C1C2 off by " << deg << " deg, " << mm << " mm; fx2 " << r.c2.intr.fx);
  CHECK(r.pairs >= 10);
  CHECK(partial >= 6);
  CHECK(r.rms_px < 0.2);
  CHECK(deg < 0.08);  // measured 0.032 deg, 0.13 mm, fx2 0.07 % off
  CHECK(mm < 0.3);
  CHECK(std::abs(r.c2.intr.fx - c2.intr.fx) / c2.intr.fx < 0.002);
  fs::remove_all(dir);
}
