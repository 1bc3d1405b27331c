// Calibration boards and finding them in images: each pattern's points in the board's frame, and the
// views of a board in a list of image files (chessboards, circle grids, ChArUco boards).
#include <glob.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "vgrip/calib/intrinsics.hpp"

namespace vgrip {

std::vector<Vec3> CalibBoard::points() const {
  std::vector<Vec3> p;
  const int first = pattern == BoardPattern::Charuco ? 1 : 0;  // ChArUco's inner corners start a square in
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      p.emplace_back((pattern == BoardPattern::AsymmetricCircles ? 2 * j + i % 2 : j + first) * spacing, (i + first) * spacing, 0.0);
  return p;
}

BoardPattern board_pattern_from_string(const std::string& s) {
  if (s == "chessboard") return BoardPattern::Chessboard;
  if (s == "circles") return BoardPattern::Circles;
  if (s == "asymmetric-circles") return BoardPattern::AsymmetricCircles;
  if (s == "charuco") return BoardPattern::Charuco;
  throw std::invalid_argument("board pattern must be chessboard, circles, asymmetric-circles or charuco, got '" + s + "'");
}

namespace {
constexpr std::pair<const char*, int> kArucoDictionaries[] = {
    {"4X4_50", cv::aruco::DICT_4X4_50},       {"4X4_100", cv::aruco::DICT_4X4_100},
    {"4X4_250", cv::aruco::DICT_4X4_250},     {"4X4_1000", cv::aruco::DICT_4X4_1000},
    {"5X5_50", cv::aruco::DICT_5X5_50},       {"5X5_100", cv::aruco::DICT_5X5_100},
    {"5X5_250", cv::aruco::DICT_5X5_250},     {"5X5_1000", cv::aruco::DICT_5X5_1000},
    {"6X6_50", cv::aruco::DICT_6X6_50},       {"6X6_100", cv::aruco::DICT_6X6_100},
    {"6X6_250", cv::aruco::DICT_6X6_250},     {"6X6_1000", cv::aruco::DICT_6X6_1000},
    {"7X7_50", cv::aruco::DICT_7X7_50},       {"7X7_100", cv::aruco::DICT_7X7_100},
    {"7X7_250", cv::aruco::DICT_7X7_250},     {"7X7_1000", cv::aruco::DICT_7X7_1000},
    {"ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL}, {"APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5},
    {"APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9},   {"APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10},
    {"APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11}};
}  // namespace

int aruco_dictionary_from_string(const std::string& s) {
  std::string known;
  for (const auto& [name, id] : kArucoDictionaries) {
    if (s == name || s == std::string("DICT_") + name) return id;
    known += (known.empty() ? "" : ", ") + std::string(name);
  }
  throw std::invalid_argument("unknown ArUco dictionary '" + s + "': one of " + known);
}

BoardView whole_view(std::vector<Vec2> px) {
  BoardView v;
  v.ids.resize(px.size());
  std::iota(v.ids.begin(), v.ids.end(), 0);
  v.px = std::move(px);
  return v;
}

std::vector<std::string> image_files(const std::string& pattern) {
  std::vector<std::string> files;
  namespace fs = std::filesystem;
  if (fs::is_directory(pattern)) {
    for (const auto& e : fs::directory_iterator(pattern))
      if (e.is_regular_file()) files.push_back(e.path().string());
  } else {
    glob_t g{};
    if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
      for (std::size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
    globfree(&g);
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::runtime_error(pattern + ": no image file matches");
  return files;
}

BoardViews detect_board_views(const std::vector<std::string>& files, const ChessboardTarget& board,
                              const std::function<void(std::size_t, std::size_t)>& progress) {
  return detect_board_views(files, CalibBoard{BoardPattern::Chessboard, board.cols, board.rows, board.square}, progress);
}

namespace {

// A ChArUco board's detector: its markers by cv::aruco::detectMarkers, the inner corners beside them by
// interpolateCornersCharuco (a local homography per corner from the two markers around it, then
// cornerSubPix on the saddle).
class CharucoDetector {
 public:
  explicit CharucoDetector(const CalibBoard& b)
      : dict_(cv::aruco::getPredefinedDictionary(aruco_dictionary_from_string(b.dictionary))),
        params_(cv::aruco::DetectorParameters::create()), spacing_(b.spacing), marker_(b.marker) {
    if (!(b.marker > 0 && b.marker < b.spacing))
      throw std::invalid_argument("a ChArUco board's marker side (--marker) must be between 0 and the square's (" +
                                  std::to_string(b.spacing) + " m), got " + std::to_string(b.marker));
    const int squares_x = b.cols + 1, squares_y = b.rows + 1, markers = squares_x * squares_y / 2;
    if (markers > dict_->bytesList.rows)
      throw std::invalid_argument("a ChArUco board of " + std::to_string(squares_x) + "x" + std::to_string(squares_y) + " squares holds " +
                                  std::to_string(markers) + " markers, the dictionary " + b.dictionary + " only " +
                                  std::to_string(dict_->bytesList.rows));
    board_ = cv::aruco::CharucoBoard::create(squares_x, squares_y, static_cast<float>(b.spacing), static_cast<float>(b.marker), dict_);
  }
  std::optional<BoardView> detect(const cv::Mat& img) const {
    std::vector<std::vector<cv::Point2f>> marker_px;
    std::vector<int> marker_ids;
    cv::aruco::detectMarkers(img, dict_, marker_px, marker_ids, params_);
    if (marker_ids.empty()) return std::nullopt;
    std::vector<cv::Point2f> px;
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(marker_px, marker_ids, img, board_, px, ids);
    if (ids.size() < kMinViewPoints || cv::aruco::testCharucoCornersCollinear(board_, ids)) return std::nullopt;
    // OpenCV 4.6's own refinement leaves the corners 0.5-1 px off the saddle (measured on its own drawing
    // of a board, blurred: 0.76 px mean, 1.0 px max); cornerSubPix run to convergence here takes them to
    // 0.00 px. Its window stays inside the white margin between a corner and the markers beside it.
    std::vector<double> side;
    for (const auto& q : marker_px) side.push_back(0.25 * cv::arcLength(q, true));
    std::nth_element(side.begin(), side.begin() + side.size() / 2, side.end());
    const double margin_px = 0.5 * (spacing_ - marker_) * side[side.size() / 2] / marker_;
    const int half = std::clamp(static_cast<int>(0.6 * margin_px), 2, 12);
    cv::cornerSubPix(img, px, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-3));
    BoardView v;
    v.ids = ids;
    for (const auto& q : px) v.px.emplace_back(q.x, q.y);
    return v;
  }

 private:
  cv::Ptr<cv::aruco::Dictionary> dict_;
  cv::Ptr<cv::aruco::DetectorParameters> params_;
  cv::Ptr<cv::aruco::CharucoBoard> board_;
  double spacing_, marker_;
};

const char* pattern_name(BoardPattern p) {
  switch (p) {
    case BoardPattern::Chessboard: return " chessboard (inner corners)";
    case BoardPattern::Charuco: return " ChArUco board (inner corners)";
    default: return " circle grid";
  }
}

}  // namespace

BoardViews detect_board_views(const std::vector<std::string>& files, const CalibBoard& board,
                              const std::function<void(std::size_t, std::size_t)>& progress) {
  const ChessboardTarget chess{board.cols, board.rows, board.spacing};
  const std::optional<CharucoDetector> charuco =
      board.pattern == BoardPattern::Charuco ? std::optional<CharucoDetector>(board) : std::nullopt;
  BoardViews out;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const cv::Mat img = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw std::runtime_error(files[i] + ": cannot be read as an image");
    if (i == 0) out.width = img.cols, out.height = img.rows;
    if (img.cols != out.width || img.rows != out.height)
      throw std::runtime_error(files[i] + ": " + std::to_string(img.cols) + "x" + std::to_string(img.rows) + ", but " + files[0] +
                               " is " + std::to_string(out.width) + "x" + std::to_string(out.height) + ": one camera's images are one size");
    std::optional<BoardView> view;
    if (board.pattern == BoardPattern::Chessboard) {
      GrayImage g;
      g.width = img.cols;
      g.height = img.rows;
      g.pixels.assign(img.datastart, img.dataend);
      if (auto px = detect_chessboard(g, chess)) view = whole_view(std::move(*px));
    } else if (charuco) {
      view = charuco->detect(img);
    } else {
      std::vector<cv::Point2f> c;
      const int flags = board.pattern == BoardPattern::Circles ? cv::CALIB_CB_SYMMETRIC_GRID : cv::CALIB_CB_ASYMMETRIC_GRID;
      if (cv::findCirclesGrid(img, cv::Size(board.cols, board.rows), c, flags)) {
        std::vector<Vec2> px;
        for (const auto& q : c) px.emplace_back(q.x, q.y);
        view = whole_view(std::move(px));
      }
    }
    if (view) {
      out.files.push_back(files[i]);
      out.file_index.push_back(i);
      out.views.push_back(std::move(*view));
    } else {
      out.not_found.push_back(files[i]);
    }
    if (progress) progress(i + 1, files.size());
  }
  if (out.views.empty())
    throw std::runtime_error("a " + std::to_string(board.cols) + "x" + std::to_string(board.rows) + pattern_name(board.pattern) +
                             " is in none of the " + std::to_string(files.size()) + " images (first: " + files[0] +
                             "); check --cols and --rows" + (charuco ? ", --marker and --dictionary" : ""));
  return out;
}

}  // namespace vgrip
