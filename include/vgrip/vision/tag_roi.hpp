// Where to look for a part's tags in the next image (issue 22's predicted-ROI detection): the box around
// the corners of the tags that face the camera, projected from the pose predicted for the exposure, grown by
// a margin for the prediction's error, aligned to the detector's decimation grid and clipped to the image.
// The whole image is searched only to (re)acquire: without a prediction, or when the region finds no pose.
#pragma once

#include <optional>

#include "vgrip/camera/camera.hpp"
#include "vgrip/vision/part_model.hpp"
#include "vgrip/vision/tag_detector.hpp"

namespace vgrip {

struct TagRoiConfig {
  bool enabled = true;
  double min_margin_px = 24;     ///< around the predicted corners, at the least
  /// Times the part's motion in the image since its last measured pose (the part's own, seen from where the
  /// camera is now): a belt that speeds up or slows by 30 % between two frames puts the part 0.3 of a
  /// frame's motion off its prediction.
  double motion_factor = 0.4;
  /// A larger region saves too little over the whole image (the detector's time goes with the pixels):
  /// the whole image then.
  double max_area_fraction = 0.8;
};

/// The region of `cam`'s image for the part at X_CW_pred (predicted) that was at X_CW_last when last
/// measured: nullopt when no tag faces the camera or a corner is behind it, or the region would be too
/// large. `align`: x0, y0 multiples of it (4x the quad decimation puts libapriltag's threshold tiles, 4
/// decimated pixels, where the whole image has them: a tag well inside is found with the same corners).
std::optional<PixelRect> predicted_tag_roi(const PinholeCamera& cam, const BoxPartModel& part, const Transform& X_CW_pred,
                                           const Transform& X_CW_last, const TagRoiConfig& cfg, int align = 1);

}  // namespace vgrip
