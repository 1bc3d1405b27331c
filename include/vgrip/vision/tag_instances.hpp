// Identical parts side by side carry the same tag ids, so matching tags by id alone mixes parts. Before
// the TagPoseEstimator matches by id, the detections of both cameras are grouped into part instances by
// where each tag alone puts its centre (PnP on its four corners, in camera 1): one part's tags lie as far
// apart as the part model has them, and a tag both cameras see lies at one place. The tag's centre is
// what one tag's PnP gives best; its turn (and so the part's centre) can be far off on a tag seen aslant.
#pragma once

#include <vector>

#include "vgrip/stereo/stereo.hpp"
#include "vgrip/vision/part_model.hpp"
#include "vgrip/vision/tag_detector.hpp"

namespace vgrip {

/// One part instance: its tags as each camera saw them (each id at most once per camera), and where its
/// tags' own poses put the part's centre, averaged, in camera 1 (rough: to tell instances apart).
struct TagInstance {
  std::vector<TagDetection> c1, c2;
  Vec3 centre_C1 = Vec3::Zero();
};

struct TagInstanceConfig {
  /// A tag belongs to a part when its centre is within this of where the part's other tags put it (their
  /// distance in the model). One tag's PnP is a few mm off at the cell's working distance; tags of two
  /// parts side by side are further apart than any two of one part, by more than this.
  double tolerance_m = 0.015;
};

/// The detections grouped into instances, the one with most tags first. Tags not on the part are left
/// out; a tag whose own PnP fails joins the only instance there is (or is one), or none. rig.X_C1C2 places camera 2's.
/// A one-camera estimator passes c2 empty.
std::vector<TagInstance> group_tag_instances(const StereoRig& rig, const BoxPartModel& part, const std::vector<TagDetection>& c1,
                                             const std::vector<TagDetection>& c2, const TagInstanceConfig& cfg = {});

}  // namespace vgrip
