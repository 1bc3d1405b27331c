// Camera calibration from views of a board (chessboard, circle grid, ChArUco): intrinsics (skew optional)
// and the 5-coefficient Plumb Bob distortion by one robust Ceres bundle over every point seen, with per-view
// errors, outlier views and the parameters' standard deviations. cv::calibrateCamera is the peer it is
// measured against.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "vgrip/calib/dataset.hpp"
#include "vgrip/calib/hand_eye.hpp"

namespace vgrip {

struct IntrinsicsOptions {
  bool skew = false;     ///< estimate K(0,1); else 0
  bool fix_k3 = false;   ///< k3 = 0
  bool no_distortion = false;  ///< a pinhole: all five coefficients 0 (what ViSP's model without distortion holds)
  double huber_px = 1.0;     ///< robust loss on each corner's residual (px, 2D); 0: plain least squares
  double huber_sigmas = 3.0; ///< > 0: then again with the threshold at this many times the corners' noise (not below huber_px)
  double outlier_factor = 3.0;  ///< a view whose RMS exceeds this times the median view's is an outlier
  int max_iterations = 200;
};

/// Names of the parameters in IntrinsicsResult::stddev, in order.
inline constexpr std::array<const char*, 10> kIntrinsicsParams = {"fx", "fy", "skew", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
/// A camera's values of kIntrinsicsParams, in that order.
inline std::array<double, 10> intrinsics_params(const PinholeCamera& c) {
  return {c.intr.fx, c.intr.fy, c.intr.skew, c.intr.cx, c.intr.cy, c.dist.k1, c.dist.k2, c.dist.p1, c.dist.p2, c.dist.k3};
}

struct IntrinsicsResult {
  CalibStatus status = CalibStatus::NotRun;
  std::string message;
  bool ok() const { return status == CalibStatus::Ok; }
  PinholeCamera camera;
  std::vector<Transform> X_CT;      ///< the board in the camera, per view
  std::vector<double> view_rms_px;  ///< per view
  double rms_px = 0;                ///< over all corners
  std::array<double, 10> stddev{};  ///< of kIntrinsicsParams (0 where fixed): sigma^2 (J^T J)^-1, sigma from the residuals
  std::vector<std::size_t> outliers;  ///< views above outlier_factor x the median view RMS, worst first
  int iterations = 0;
};

/// A planar calibration board: what the detector finds on it, where, in the detector's order.
enum class BoardPattern { Chessboard, Circles, AsymmetricCircles, Charuco };
struct CalibBoard {
  BoardPattern pattern = BoardPattern::Chessboard;
  /// Inner corners (chessboard, ChArUco: one less than its squares), or circles per row and rows of circles.
  int cols = 9, rows = 6;
  /// The square's side; circles: the distance between neighbours; asymmetric circles: OpenCV's
  /// convention, circle j of row i at ((2 j + i mod 2) s, i s).
  double spacing = 0.0236;
  /// ChArUco: the markers' side (m, less than the square) and their ArUco dictionary, by OpenCV's name
  /// without DICT_ (4X4_50 ... 7X7_1000, ARUCO_ORIGINAL, APRILTAG_36h11, ...). The markers' ids start
  /// at 0 in the board's first white square, as cv::aruco::CharucoBoard::create lays them out.
  double marker = 0;
  std::string dictionary = "6X6_250";
  /// In the board's frame, z = 0. ChArUco: inner corner j of row i at ((j + 1) s, (i + 1) s), OpenCV's
  /// chessboardCorners (corner id i * cols + j).
  std::vector<Vec3> points() const;
};
BoardPattern board_pattern_from_string(const std::string& s);  ///< chessboard, circles, asymmetric-circles, charuco
/// OpenCV's cv::aruco::PREDEFINED_DICTIONARY_NAME for a name such as "6X6_250"; throws naming the known ones.
int aruco_dictionary_from_string(const std::string& s);

/// The points of a board found in one image: px[k] shows board point ids[k] (CalibBoard::points() order).
/// A chessboard or a circle grid is found whole; a ChArUco board shows the corners beside the markers
/// found, so a view may hold part of the board (the board at the image's edges and corners, where the
/// lens distorts most, is what such views add).
struct BoardView {
  std::vector<int> ids;
  std::vector<Vec2> px;
};
BoardView whole_view(std::vector<Vec2> px);  ///< every point of the board, in order (ids 0..n-1)

/// views[i]: the board's points (CalibBoard::points() order) in view i. Needs 3 views or more; every
/// view must hold every point.
IntrinsicsResult calibrate_intrinsics(const std::vector<Vec3>& board_points, int width, int height,
                                      const std::vector<std::vector<Vec2>>& views, const IntrinsicsOptions& opt = {});
/// The same from views of part of the board: each view needs kMinViewPoints points or more, each id once
/// and on the board.
inline constexpr std::size_t kMinViewPoints = 6;
IntrinsicsResult calibrate_intrinsics(const std::vector<Vec3>& board_points, int width, int height, const std::vector<BoardView>& views,
                                      const IntrinsicsOptions& opt = {});
/// The same for a chessboard (ChessboardTarget::corners() order).
IntrinsicsResult calibrate_intrinsics(const ChessboardTarget& board, int width, int height,
                                      const std::vector<std::vector<Vec2>>& views, const IntrinsicsOptions& opt = {});

/// A stereo pair from synchronised shots: each camera calibrated on its own views, then one bundle
/// over both cameras' corners with each shot's board pose in camera 1 and the pair's X_C1C2.
struct StereoResult {
  CalibStatus status = CalibStatus::NotRun;
  std::string message;
  bool ok() const { return status == CalibStatus::Ok; }
  IntrinsicsResult cam1, cam2;             ///< each camera alone (the bundle's start)
  PinholeCamera c1, c2;                    ///< after the pair's bundle
  Transform X_C1C2 = Transform::Identity();
  std::array<double, 10> stddev1{}, stddev2{};
  std::array<double, 6> X_C1C2_stddev{};   ///< rotation vector (rad), translation (m)
  std::vector<double> view_rms1, view_rms2;  ///< per view each camera saw, in shot order
  double rms_px = 0;
  int pairs = 0;  ///< shots where both saw the board
  int iterations = 0;
};
/// views1[i], views2[i]: shot i in each camera (nullopt: the board not found there).
StereoResult calibrate_stereo(const std::vector<Vec3>& board_points, int width1, int height1, int width2, int height2,
                              const std::vector<std::optional<std::vector<Vec2>>>& views1,
                              const std::vector<std::optional<std::vector<Vec2>>>& views2, const IntrinsicsOptions& opt = {});
/// The same from views of part of the board (ChArUco).
StereoResult calibrate_stereo(const std::vector<Vec3>& board_points, int width1, int height1, int width2, int height2,
                              const std::vector<std::optional<BoardView>>& views1, const std::vector<std::optional<BoardView>>& views2,
                              const IntrinsicsOptions& opt = {});
inline StereoResult calibrate_stereo(const ChessboardTarget& board, int width1, int height1, int width2, int height2,
                                     const std::vector<std::optional<std::vector<Vec2>>>& views1,
                                     const std::vector<std::optional<std::vector<Vec2>>>& views2, const IntrinsicsOptions& opt = {}) {
  return calibrate_stereo(board.corners(), width1, height1, width2, height2, views1, views2, opt);
}

/// Image files a pattern names: a glob (`DIR/*.png`), or a folder (its files, sorted). Throws when
/// nothing matches.
std::vector<std::string> image_files(const std::string& pattern);

/// The board found in each image: views in file order, the images it was not found in, the image size.
struct BoardViews {
  int width = 0, height = 0;
  std::vector<std::string> files;  ///< one per view
  std::vector<std::size_t> file_index;  ///< per view, its place in the list of files
  std::vector<BoardView> views;
  std::vector<std::string> not_found;
};
/// Chessboards by cv::findChessboardCornersSB (detect_chessboard), circle grids by cv::findCirclesGrid,
/// ChArUco boards by cv::aruco (markers, then the corners between them, refined to the saddle; a view
/// needs kMinViewPoints corners not all on one line). Throws std::runtime_error naming the file:
/// unreadable, of another size than the first, or (after all) the board found in none of them; and a
/// ChArUco board that its dictionary cannot fill.
BoardViews detect_board_views(const std::vector<std::string>& files, const CalibBoard& board,
                              const std::function<void(std::size_t done, std::size_t total)>& progress = nullptr);
/// The same for a chessboard.
BoardViews detect_board_views(const std::vector<std::string>& files, const ChessboardTarget& board,
                              const std::function<void(std::size_t done, std::size_t total)>& progress = nullptr);

}  // namespace vgrip
