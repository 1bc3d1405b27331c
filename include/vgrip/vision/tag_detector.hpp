// AprilTag 36h11 detection on vgrip images through ViSP's vpDetectorAprilTag, with the corners moved
// to vgrip's pixel convention (the detector reports them half a pixel down-right) and put in the part
// model's corner order.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "vgrip/camera/image.hpp"
#include "vgrip/geometry/transform.hpp"

namespace vgrip {

using Vec2 = Eigen::Vector2d;

struct TagDetection {
  int id = -1;
  /// Corners in the order of TagPlacement::corners_W (top-left, top-right, bottom-right, bottom-left of
  /// the printed face), pixel centres at integers.
  std::array<Vec2, 4> corners;
};

struct TagDetectorConfig {
  float quad_decimate = 1.0f;  ///< 2 halves the detection time at 640x480 (and the corner precision)
  int threads = 1;
  bool refine_edges = true;       ///< fit the quad's edges on the full image (what keeps decimation precise)
  double decode_sharpening = 0.25;  ///< AprilTag's sharpening before decoding (its default)
  double min_side_px = 12;     ///< smaller quads are too unreliable to use
  double border_margin_px = 4; ///< a tag with a corner this close to the image edge is cut off: dropped
};

class TagDetector {
 public:
  explicit TagDetector(const TagDetectorConfig& cfg = {});
  ~TagDetector();
  /// Tags found in an 8-bit image; an empty or inconsistent image gives none.
  std::vector<TagDetection> detect(const GrayImage& img);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  TagDetectorConfig cfg_;
};

}  // namespace vgrip
