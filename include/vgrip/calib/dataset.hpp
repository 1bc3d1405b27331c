// Hand-eye calibration datasets (YAML, format of issue 3): a planar chessboard target, one or two
// cameras, and stations with the robot pose (X_RF or KUKA frame) and the target's corner pixels
// (given, or detected in images).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "vgrip/camera/camera.hpp"
#include "vgrip/camera/image.hpp"

namespace vgrip {

struct ChessboardTarget {
  int cols = 0, rows = 0;  ///< inner corners
  double square = 0;       ///< metres
  /// Corner i = (i % cols, i / cols) * square, z = 0, in the target frame T.
  std::vector<Vec3> corners() const;
};

struct CalibStation {
  Transform X_RF;
  /// Per camera name ("C1", "C2"): one pixel per corner in corner order; a camera that saw nothing is absent.
  std::map<std::string, std::vector<Vec2>> pixels;
};

struct CalibDataset {
  ChessboardTarget target;
  std::map<std::string, PinholeCamera> cameras;
  std::vector<CalibStation> stations;
};

/// Reads and validates a dataset; image paths are relative to the dataset file. Corners detected in
/// images of a board with cols + rows even (which looks the same turned 180 deg) are put in one order by
/// align_board_turns (rig_calibration.hpp); images of a square board are refused. Throws
/// std::runtime_error naming the station and the problem (NaN, wrong corner count, unknown camera,
/// undetectable chessboard, missing keys).
CalibDataset load_calib_dataset(const std::string& path);
/// Writes X_RF and pixels (never images).
void save_calib_dataset(const CalibDataset& d, const std::string& path);
/// Writes a station plan in the dataset format: each station's X_RF as the KUKA frame to jog to (mm,
/// deg) and, in place of pixels, the images to record there (images/c1_001.png, ...). Once those
/// images exist the file is a dataset that load_calib_dataset reads.
/// `image_prefix` goes before the names: "intr_" gives images/intr_c1_001.png.
void save_calib_plan(const CalibDataset& d, const std::string& path, const std::string& image_prefix = "");

/// Detects the inner corners of a chessboard in an 8-bit image with cv::findChessboardCornersSB and
/// orders them so that corner 0 is the same physical corner in every view (by the colour of the
/// outer square beyond it, when cols + rows is odd). With the image's camera the corners are found in the
/// undistorted image and mapped back through the lens (the detector fits straight edges). nullopt when
/// the board is not found.
std::optional<std::vector<Vec2>> detect_chessboard(const std::string& image_path, const ChessboardTarget& target,
                                                   const PinholeCamera* camera = nullptr);
/// The same on an image in memory.
std::optional<std::vector<Vec2>> detect_chessboard(const GrayImage& image, const ChessboardTarget& target,
                                                   const PinholeCamera* camera = nullptr);

/// The 16 numbers of X, row-major, as datasets and calibration files store them.
std::vector<double> row_major(const Transform& X);

}  // namespace vgrip
