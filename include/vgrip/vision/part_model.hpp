// The parts vgrip grips in the demo cell: boxes with an AprilTag (36h11 unless told) centred on each face. The model
// gives the tags' corner positions in the part frame W (what the tracker fits to) and the textured
// quads a renderer draws.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "vgrip/camera/image.hpp"
#include "vgrip/geometry/transform.hpp"
#include "vgrip/vision/render.hpp"
#include "vgrip/vision/tag_detector.hpp"

namespace vgrip {

struct TagPlacement {
  int id = 0;
  std::shared_ptr<const GrayImage> texture;  ///< the tag's texture (made once)
  double size = 0;     ///< side of the square the detector's corners bound (tag_border_fraction), metres
  Transform X_WT;      ///< tag frame in the part: origin at the tag centre, x right, y down, z into the part
  TagFamily family = TagFamily::Tag36h11;
  /// Black-square corners in W, in the order the detector reports them for an upright tag seen head on:
  /// top-left, top-right, bottom-right, bottom-left of the printed face.
  std::array<Vec3, 4> corners_W() const;
};

/// The cell's part, the one place its size is set: a box of 100 x 80 x 60 mm (the simulator's parts, the
/// tracker's default model, the demo's part), metres.
inline const Vec3 kCellPartSize(0.10, 0.08, 0.06);

struct BoxPartModel {
  Vec3 size = kCellPartSize;  ///< edges along W's x, y, z; W at the box centre
  std::uint8_t face_gray = 70;          ///< the box's paint
  /// Each face's grey instead (+x, -x, +y, -y, +z, -z), as light falls on a real box: where faces meet an
  /// edge tracker sees an edge. Empty: face_gray on all, only the box's outline stands out.
  std::vector<std::uint8_t> face_grays;
  std::shared_ptr<const GrayImage> face_texture;  ///< printed on every face instead of the paint (optional)
  std::vector<TagPlacement> tags;

  /// A box with one tag of the family per face, ids first_id .. first_id + 5 (+x, -x, +y, -y, +z, -z), each
  /// tag's size `fill` of the face's shorter side. std::invalid_argument when the family has no such ids.
  static BoxPartModel with_tags(const Vec3& size, int first_id, double fill = 0.6, TagFamily family = TagFamily::Tag36h11);
  /// Quads for a renderer: six faces and the tags on them, in the camera frame given X_CW.
  std::vector<TexturedQuad> quads(const Transform& X_CW) const;
  /// The 8 corners in W; corner i has +x if i & 1, +y if i & 2, +z if i & 4.
  std::array<Vec3, 8> corners() const;
  /// The box as a ViSP .cao model (metres, frame W): 8 points, 6 faces wound counter-clockwise seen
  /// from outside (else ViSP takes hidden faces for visible ones), for vpMbGenericTracker.
  std::string cao() const;
};

}  // namespace vgrip
