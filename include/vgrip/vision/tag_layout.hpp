// The AprilTags on a part that comes as a ViSP .cao model, which the .cao cannot say: their family,
// ids and corners in the model's frame, in a YAML file written from the part's drawing (the demo writes
// its part's), so that `vgrip track` starts a model's track from its tags and re-starts it when lost.
//
//   family: tag36h11
//   tags:                # corners of the square the detector's corners bound (the tag size's), in the
//     - id: 4            # model's frame, metres: top-left, top-right, bottom-right, bottom-left of the
//       corners: [[-0.02, -0.02, 0.03], [0.02, -0.02, 0.03], [0.02, 0.02, 0.03], [-0.02, 0.02, 0.03]]
//                        # printed face read upright
#pragma once

#include <array>
#include <string>
#include <vector>

#include "vgrip/vision/part_model.hpp"

namespace vgrip {

struct TagLayout {
  TagFamily family = TagFamily::Tag36h11;
  std::vector<TagPlacement> tags;
};

/// The tag whose corners are these (each a point of the model's frame W, in TagPlacement::corners_W's
/// order). std::invalid_argument unless they form a square (sides and diagonals within 1 %, flat within
/// 1 % of the side) of at least 1 mm.
TagPlacement tag_from_corners(int id, const std::array<Vec3, 4>& corners_W, TagFamily family);

/// std::runtime_error naming the file and the entry on anything missing, malformed or repeated, an id
/// the family does not have, or corners that are not a square.
TagLayout load_tag_layout(const std::string& path);
/// Every digit of a double. std::runtime_error when the file cannot be written.
void save_tag_layout(const TagLayout& layout, const std::string& path);

}  // namespace vgrip
