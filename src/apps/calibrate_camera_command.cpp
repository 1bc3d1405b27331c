// `vgrip calibrate camera|stereo`: a camera's intrinsics, or a stereo pair's, from images of a board.
#include "calibrate_command.hpp"
#include "report_errors.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "vgrip/calib/intrinsics.hpp"
#include "vgrip/camera/camera_io.hpp"
#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/units.hpp"

namespace vgrip::apps {

namespace {

struct CameraArgs {
  std::string images, out, report, format = "opencv", pattern = "chessboard";
  CalibBoard target;
  IntrinsicsOptions opt;
  bool drop_outliers = false;
};

struct StereoArgs {
  std::string images1, images2, out, pattern = "chessboard";
  CalibBoard target;
  IntrinsicsOptions opt;
};

// Intrinsics from chessboard images: every view's error, outlier views named (and dropped with
// --drop-outliers, once), the parameters with their standard deviations; nothing written on failure.
int run_camera(const CameraArgs& a) {
  const std::vector<std::string> files = image_files(a.images);
  std::cerr << "calibrate camera: " << files.size() << " images, a " << a.target.cols << "x" << a.target.rows << " " << a.pattern
            << " of " << a.target.spacing * 1e3 << " mm spacing\n";
  BoardViews bv = detect_board_views(files, a.target, [](std::size_t done, std::size_t total) {
    if (done % 10 == 0 || done == total) std::fprintf(stderr, "detect: %zu/%zu images\n", done, total);
  });
  for (const std::string& f : bv.not_found) std::cerr << "no board in " << f << ": not used\n";
  IntrinsicsResult r = calibrate_intrinsics(a.target.points(), bv.width, bv.height, bv.views, a.opt);
  if (!r.ok()) throw std::runtime_error(std::string(to_string(r.status)) + ": " + r.message);
  std::vector<std::string> dropped;
  if (a.drop_outliers && !r.outliers.empty()) {
    std::vector<bool> out(bv.views.size(), false);
    for (std::size_t i : r.outliers) out[i] = true, dropped.push_back(bv.files[i]);
    BoardViews kept = bv;
    kept.files.clear();
    kept.views.clear();
    for (std::size_t i = 0; i < bv.views.size(); ++i)
      if (!out[i]) kept.files.push_back(bv.files[i]), kept.views.push_back(bv.views[i]);
    for (const std::string& f : dropped) std::cerr << "dropped " << f << " (outlier view)\n";
    r = calibrate_intrinsics(a.target.points(), kept.width, kept.height, kept.views, a.opt);
    if (!r.ok()) throw std::runtime_error("without the outlier views: " + std::string(to_string(r.status)) + ": " + r.message);
    bv = kept;
  }
  nlohmann::json views = nlohmann::json::array();
  for (std::size_t i = 0; i < bv.views.size(); ++i) {
    const bool outlier = std::find(r.outliers.begin(), r.outliers.end(), i) != r.outliers.end();
    std::fprintf(stderr, "  %-40s %.3f px, %zu points%s\n", bv.files[i].c_str(), r.view_rms_px[i], bv.views[i].ids.size(),
                 outlier ? "  outlier" : "");
    views.push_back({{"image", bv.files[i]}, {"rms_px", r.view_rms_px[i]}, {"points", bv.views[i].ids.size()}, {"outlier", outlier}});
  }
  if (!r.outliers.empty() && !a.drop_outliers)
    std::cerr << r.outliers.size() << " outlier view(s), more than " << a.opt.outlier_factor
              << " times the median view's error: --drop-outliers calibrates without them\n";
  const PinholeCamera& c = r.camera;
  const std::array<double, 10> v = intrinsics_params(c);
  nlohmann::json params, stddev;
  for (int i = 0; i < 10; ++i) {
    params[kIntrinsicsParams[i]] = v[i];
    stddev[kIntrinsicsParams[i]] = r.stddev[i];
    std::fprintf(stderr, "  %-5s %14.6f +- %.6f\n", kIntrinsicsParams[i], v[i], r.stddev[i]);
  }
  std::fprintf(stderr, "rms %.3f px over %zu views\n", r.rms_px, bv.views.size());
  nlohmann::json visp;
  if (a.format == "ros") {
    save_camera_ros(c, a.out);
  } else if (a.format == "visp") {
    const VispDistortionFit fit = save_camera_visp(c, a.out);
    std::fprintf(stderr, "visp: kud %.6f kdu %.6f leave %.3f / %.3f px (max) of the Plumb Bob lens\n", fit.kud, fit.kdu, fit.kud_max_px,
                 fit.kdu_max_px);
    visp = {{"kud", fit.kud}, {"kdu", fit.kdu}, {"kud_max_px", fit.kud_max_px}, {"kdu_max_px", fit.kdu_max_px},
            {"kud_rms_px", fit.kud_rms_px}, {"kdu_rms_px", fit.kdu_rms_px}};
  } else {
    save_camera_opencv(c, a.out);
  }
  if (!a.report.empty()) {
    const nlohmann::json report = {{"rms_px", r.rms_px},  {"views", views},          {"parameters", params},
                                   {"stddev", stddev},    {"width", bv.width},       {"height", bv.height},
                                   {"not_found", bv.not_found}, {"dropped", dropped}, {"iterations", r.iterations},
                                   {"visp_fit", visp}};
    std::ofstream f(a.report);
    f << report.dump(1) << "\n";
    if (!f) throw std::runtime_error("cannot write " + a.report);
  }
  std::cout << "wrote " << a.out << " (" << a.format << "): fx " << c.intr.fx << " fy " << c.intr.fy << " cx " << c.intr.cx << " cy "
            << c.intr.cy << ", rms " << r.rms_px << " px\n";
  return 0;
}

nlohmann::json camera_params_json(const PinholeCamera& c, const std::array<double, 10>& sd) {
  const std::array<double, 10> v = intrinsics_params(c);
  nlohmann::json j;
  for (int i = 0; i < 10; ++i) j[kIntrinsicsParams[i]] = {{"value", v[i]}, {"stddev", sd[i]}};
  return j;
}

// A stereo pair from synchronised image lists (the n-th file of each, sorted by name, is one shot):
// DIR/camera1.yaml, DIR/camera2.yaml, DIR/stereo.yaml (X_C1C2) and DIR/report.json.
int run_stereo(const StereoArgs& a) {
  const std::vector<std::string> f1 = image_files(a.images1), f2 = image_files(a.images2);
  if (f1.size() != f2.size())
    throw std::runtime_error(a.images1 + " names " + std::to_string(f1.size()) + " images, " + a.images2 + " " +
                             std::to_string(f2.size()) + ": the pairs are the n-th file of each, sorted by name");
  const auto progress = [](const char* cam) {
    return [cam](std::size_t done, std::size_t total) {
      if (done % 10 == 0 || done == total) std::fprintf(stderr, "detect %s: %zu/%zu images\n", cam, done, total);
    };
  };
  const BoardViews b1 = detect_board_views(f1, a.target, progress("camera 1"));
  const BoardViews b2 = detect_board_views(f2, a.target, progress("camera 2"));
  std::vector<std::optional<BoardView>> v1(f1.size()), v2(f2.size());
  for (std::size_t i = 0; i < b1.views.size(); ++i) v1[b1.file_index[i]] = b1.views[i];
  for (std::size_t i = 0; i < b2.views.size(); ++i) v2[b2.file_index[i]] = b2.views[i];
  for (const std::string& f : b1.not_found) std::cerr << "no board in " << f << "\n";
  for (const std::string& f : b2.not_found) std::cerr << "no board in " << f << "\n";
  const StereoResult r = calibrate_stereo(a.target.points(), b1.width, b1.height, b2.width, b2.height, v1, v2, a.opt);
  if (!r.ok()) throw std::runtime_error(std::string(to_string(r.status)) + ": " + r.message);
  namespace fs = std::filesystem;
  fs::create_directories(a.out);
  save_camera_opencv(r.c1, (fs::path(a.out) / "camera1.yaml").string());
  save_camera_opencv(r.c2, (fs::path(a.out) / "camera2.yaml").string());
  {
    YAML::Emitter y;
    y.SetDoublePrecision(17);
    y << YAML::BeginMap << YAML::Key << "X_C1C2" << YAML::Value << YAML::Flow << row_major(r.X_C1C2);
    y << YAML::Key << "kuka" << YAML::Value << format_kuka_frame(kuka_from_transform(r.X_C1C2)) << YAML::EndMap;
    std::ofstream f(fs::path(a.out) / "stereo.yaml");
    f << y.c_str() << "\n";
    if (!f) throw std::runtime_error("cannot write " + (fs::path(a.out) / "stereo.yaml").string());
  }
  nlohmann::json report = {{"rms_px", r.rms_px},
                           {"pairs", r.pairs},
                           {"camera1", camera_params_json(r.c1, r.stddev1)},
                           {"camera2", camera_params_json(r.c2, r.stddev2)},
                           {"camera1_alone_rms_px", r.cam1.rms_px},
                           {"camera2_alone_rms_px", r.cam2.rms_px},
                           {"X_C1C2", row_major(r.X_C1C2)},
                           {"X_C1C2_stddev", {{"rotation_deg", Vec3(r.X_C1C2_stddev[0], r.X_C1C2_stddev[1], r.X_C1C2_stddev[2]).norm() / kDeg},
                                              {"translation_mm", Vec3(r.X_C1C2_stddev[3], r.X_C1C2_stddev[4], r.X_C1C2_stddev[5]).norm() * 1e3}}},
                           {"view_rms1_px", r.view_rms1},
                           {"view_rms2_px", r.view_rms2},
                           {"not_found", b1.not_found}};
  for (const std::string& f : b2.not_found) report["not_found"].push_back(f);
  std::ofstream f(fs::path(a.out) / "report.json");
  f << report.dump(1) << "\n";
  std::fprintf(stderr, "camera 1 alone %.3f px, camera 2 alone %.3f px; the pair over %d shots in both: %.3f px\n", r.cam1.rms_px,
               r.cam2.rms_px, r.pairs, r.rms_px);
  std::cout << "wrote " << a.out << "/camera1.yaml, camera2.yaml, stereo.yaml (X_C1C2 "
            << format_kuka_frame(kuka_from_transform(r.X_C1C2)) << ") and report.json\n";
  return 0;
}

// --cols, --rows, --square and --pattern of the board that camera and stereo calibration look for.
void add_board_options(CLI::App* c, CalibBoard& board, std::string& pattern) {
  c->add_option("--cols", board.cols, "board: inner corners along x")->required()->check(CLI::Range(2, 100));
  c->add_option("--rows", board.rows, "board: inner corners along y")->required()->check(CLI::Range(2, 100));
  c->add_option("--square", board.spacing,
                "board: square size, m; circles: centre to centre; asymmetric circles: OpenCV's spacing (circle j of row i at "
                "((2j + i mod 2) s, i s))")
      ->required()
      ->check(CLI::PositiveNumber);
  c->add_option("--pattern", pattern,
                "chessboard (inner corners), circles or asymmetric-circles (--cols circles per row), or charuco (inner corners: one "
                "less than the squares; needs --marker)")
      ->check(CLI::IsMember({"chessboard", "circles", "asymmetric-circles", "charuco"}))
      ->each([&board](const std::string& s) { board.pattern = board_pattern_from_string(s); });
  c->add_option("--marker", board.marker, "charuco: the markers' side, m (less than --square)")->check(CLI::PositiveNumber);
  c->add_option("--dictionary", board.dictionary, "charuco: the markers' ArUco dictionary, OpenCV's name without DICT_ (default 6X6_250)")
      ->check([](const std::string& s) {
        try {
          aruco_dictionary_from_string(s);
          return std::string();
        } catch (const std::exception& e) {
          return std::string(e.what());
        }
      });
}

}  // namespace

void add_camera_calibration_commands(CLI::App* cal, int& exit_code) {
  auto ca = std::make_shared<CameraArgs>();
  CLI::App* cc = cal->add_subcommand("camera", "Calibrate one camera's intrinsics and distortion from chessboard images");
  cc->add_option("--images", ca->images, "the images: a glob ('DIR/*.png', quoted) or a folder")->required();
  add_board_options(cc, ca->target, ca->pattern);
  cc->add_flag("--skew", ca->opt.skew, "estimate the skew K(0,1) (default 0)");
  cc->add_flag("--fix-k3", ca->opt.fix_k3, "k3 = 0 (a lens with little distortion, or few views)");
  cc->add_flag("--no-distortion", ca->opt.no_distortion, "a pinhole: no distortion coefficients (ViSP's model without distortion)");
  cc->add_flag("--drop-outliers", ca->drop_outliers, "calibrate again without the outlier views");
  cc->add_option("--format", ca->format,
                 "opencv (FileStorage YAML), ros (camera_info) or visp (vpXmlParserCamera XML: no skew, one radial coefficient "
                 "fitted, refused where it leaves more than 0.5 px)")
      ->check(CLI::IsMember({"opencv", "ros", "visp"}));
  cc->add_option("--out", ca->out, "camera file")->required();
  cc->add_option("--report", ca->report, "JSON report: rms_px, per-view errors, parameters and their standard deviations");
  cc->callback([ca, &exit_code] { exit_code = report_errors("calibrate camera", [&] { return run_camera(*ca); }); });

  auto sta = std::make_shared<StereoArgs>();
  CLI::App* st = cal->add_subcommand("stereo", "Calibrate a stereo pair (both cameras and X_C1C2) from synchronised chessboard images");
  st->add_option("--images1", sta->images1, "camera 1's images: a glob (quoted) or a folder; the n-th by name pairs with camera 2's n-th")
      ->required();
  st->add_option("--images2", sta->images2, "camera 2's images")->required();
  add_board_options(st, sta->target, sta->pattern);
  st->add_flag("--skew", sta->opt.skew, "estimate each camera's skew");
  st->add_flag("--fix-k3", sta->opt.fix_k3, "k3 = 0 in both");
  st->add_option("--out", sta->out, "folder: camera1.yaml, camera2.yaml, stereo.yaml, report.json")->required();
  st->callback([sta, &exit_code] { exit_code = report_errors("calibrate stereo", [&] { return run_stereo(*sta); }); });
}

}  // namespace vgrip::apps
