#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "vgrip/calib/refine.hpp"
#include "vgrip/calib/synth.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/vision/render.hpp"

using namespace vgrip;

namespace {
constexpr double kDeg = M_PI / 180.0;

// The board turned 180 deg about its centre, in its own frame: corner i <-> corner n - 1 - i.
Transform board_turn(const ChessboardTarget& t) {
  return make_transform(Vec3(-1, -1, 1).asDiagonal().toDenseMatrix(), Vec3((t.cols - 1) * t.square, (t.rows - 1) * t.square, 0));
}

std::vector<std::set<std::string>> every_view(const CalibDataset& d) {
  std::vector<std::set<std::string>> v;
  for (const CalibStation& s : d.stations) {
    v.emplace_back();
    for (const auto& [cam, px] : s.pixels) v.back().insert(cam);
  }
  return v;
}
}  // namespace

TEST_CASE("views of a symmetric board numbered from the wrong end are turned back, eye-in-hand and eye-to-hand", "[calib]") {
  for (bool eye_to_hand : {false, true}) {
    SynthOptions o;
    o.eye_to_hand = eye_to_hand;
    o.seed = 5;
    const SynthDataset s = make_synth_dataset(o);
    CalibDataset d = s.data;
    const std::vector<std::pair<std::size_t, std::string>> flipped = {{2, "C1"}, {5, "C1"}, {7, "C1"}, {3, "C2"}, {5, "C2"}, {11, "C2"}, {14, "C2"}};
    for (const auto& [k, cam] : flipped) std::reverse(d.stations[k].pixels.at(cam).begin(), d.stations[k].pixels.at(cam).end());
    INFO("eye-to-hand " << eye_to_hand);
    CHECK(align_board_turns(d, every_view(d)) == static_cast<int>(flipped.size()));
    for (std::size_t k = 0; k < d.stations.size(); ++k)
      for (const auto& [cam, px] : d.stations[k].pixels) CHECK(px == s.data.stations[k].pixels.at(cam));
    // Views not listed as turnable keep their order; an odd board (colours tell its ends apart) is left alone.
    CalibDataset fixed = d;
    std::reverse(fixed.stations[4].pixels.at("C1").begin(), fixed.stations[4].pixels.at("C1").end());
    CHECK(align_board_turns(fixed, std::vector<std::set<std::string>>(fixed.stations.size())) == 0);
    CalibDataset odd = d;
    odd.target.cols = 7;
    CHECK(align_board_turns(odd, every_view(odd)) == 0);
  }
}

TEST_CASE("rendered chessboard images: the dataset reader numbers every view of an 8x6 board alike, and the rig calibrates", "[calib][scenario]") {
  // Eye-to-hand: the flange turns the board 180 deg about its normal at every other station, so the
  // detector's order (by where the corners lie in the image) starts at the other end there.
  SynthOptions o;
  o.eye_to_hand = true;
  o.planned = true;
  o.noise_px = 0;
  SynthDataset s = make_synth_dataset(o);
  const ChessboardTarget& t = s.data.target;
  const Transform F = board_turn(t);
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "vgrip_calib_board_turn";
  fs::remove_all(dir);
  fs::create_directories(dir / "images");
  std::map<std::string, CameraRenderer> renderers;
  for (const auto& [cam, c] : s.data.cameras) renderers.emplace(cam, CameraRenderer(c));
  const auto texture = chessboard_texture(t.cols, t.rows, 16);
  std::mt19937 rng(3);
  for (std::size_t k = 0; k < s.data.stations.size(); ++k) {
    // X_RF carries the board (X_FT) to the planned view; at odd stations the same view turned.
    if (k % 2 == 1) s.data.stations[k].X_RF = s.data.stations[k].X_RF * s.X_FT * F * s.X_FT.inverse();
    for (const auto& [cam, r] : renderers) {
      const Transform X_CT = s.hand(cam).inverse() * s.data.stations[k].X_RF * s.X_FT;
      const GrayImage img = r.render({chessboard_quad(t.cols, t.rows, t.square, X_CT, texture)}, 128, 2.0, rng);
      char name[64];
      std::snprintf(name, sizeof name, "images/%s_%03zu.png", cam == "C1" ? "c1" : "c2", k + 1);
      cv::imwrite((dir / name).string(), cv::Mat(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data())));
    }
  }
  save_calib_plan(s.data, (dir / "dataset.yaml").string());
  // What the detector gives at a turned station is numbered from the other end than at an unturned one.
  const auto raw0 = detect_chessboard((dir / "images/c1_001.png").string(), t);
  const auto raw1 = detect_chessboard((dir / "images/c1_002.png").string(), t);
  REQUIRE(raw0);
  REQUIRE(raw1);
  const auto truth_px = [&](std::size_t k, const std::string& cam, int corner) {
    const Transform X_CT = s.hand(cam).inverse() * s.data.stations[k].X_RF * s.X_FT;
    return *s.data.cameras.at(cam).project(X_CT * t.corners()[static_cast<std::size_t>(corner)]);
  };
  const bool raw0_forward = ((*raw0)[0] - truth_px(0, "C1", 0)).norm() < 1.0;
  const bool raw1_forward = ((*raw1)[0] - truth_px(1, "C1", 0)).norm() < 1.0;
  CHECK(raw0_forward != raw1_forward);

  const CalibDataset d = load_calib_dataset((dir / "dataset.yaml").string());
  REQUIRE(d.stations.size() == 15);
  // Every view in one order: corner 0 is the same physical corner everywhere (this end or the other).
  const int n = t.cols * t.rows;
  const bool forward = (d.stations[0].pixels.at("C1")[0] - truth_px(0, "C1", 0)).norm() < 1.0;
  double worst = 0, sum2 = 0;
  int count = 0;
  for (std::size_t k = 0; k < d.stations.size(); ++k) {
    REQUIRE(d.stations[k].pixels.size() == 2);
    for (const auto& [cam, px] : d.stations[k].pixels)
      for (int i = 0; i < n; ++i) {
        const Vec2 dv = px[static_cast<std::size_t>(i)] - truth_px(k, cam, forward ? i : n - 1 - i);
        const double e = dv.norm();
        worst = std::max(worst, e);
        sum2 += e * e;
        ++count;
      }
  }
  INFO("detected corners against the truth: RMS " << std::sqrt(sum2 / count) << " px, worst " << worst << " px");
  CHECK(std::sqrt(sum2 / count) < 0.3);
  CHECK(worst < 1.0);  // one corner in the wrong order would be tens of pixels off
  const ClosedFormRig cf = calibrate_closed_form(d, HandEyeMethod::Park, true);
  REQUIRE(cf.ok());
  const LsqResult l = refine_lsq(d, cf.calib);
  REQUIRE(l.ok());
  for (const char* cam : {"C1", "C2"}) {
    // Measured: C1 0.017 deg 0.08 mm, C2 0.013 deg 0.07 mm (0.30 and 0.36 mm with the corners found in
    // the distorted images, whose scale the detector got 0.1 % short).
    INFO(cam);
    CHECK(rotation_distance(l.calib.X_hand.at(cam).linear(), s.hand(cam).linear()) / kDeg < 0.05);
    CHECK((l.calib.X_hand.at(cam).translation() - s.hand(cam).translation()).norm() < 0.2e-3);
  }
}
