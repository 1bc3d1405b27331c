// The tracker as an LCM node: on each stereo_image_t, AprilTags in both images, the part's pose and
// features by stereo, published as features_t stamped with the exposure time of the images (not the
// processing time). Publishes nothing rather than a wrong pose; health once a second of message time.
#pragma once

#include <lcm/lcm-cpp.hpp>
#include <memory>

#include "vgrip/msgs/channels.hpp"
#include "vgrip/nodes/inbox.hpp"
#include "vgrip/vision/tag_pose.hpp"

namespace vgrip::nodes {

struct TrackerNodeConfig {
  StereoRig rig;
  BoxPartModel part = BoxPartModel::with_tags(Vec3(0.10, 0.08, 0.06), 0);
  /// Quads searched on a 3x decimated image (the part's tags are 100+ px wide at the working distance;
  /// AprilTag refines the edges on the full image): 4.3 ms instead of 27 ms a stereo pair in the demo,
  /// grasp errors unchanged (0.29 vs 0.28 mm median over the same two parts).
  TagDetectorConfig detector = [] {
    TagDetectorConfig d;
    d.quad_decimate = 3.0f;
    return d;
  }();
  TagPoseConfig pose;
  EpipolarMonitorConfig epipolar;
  msgs::Channels channels;
  std::int64_t max_image_age_us = 200000;  ///< older images than this behind the newest are dropped
  bool parallel_cameras = true;            ///< detect in the two images on two threads
};

class TrackerNode {
 public:
  TrackerNode(lcm::LCM& lcm, const TrackerNodeConfig& cfg);
  const Health& health() const { return health_; }
  const EpipolarMonitor& epipolar() const { return monitor_; }
  std::int64_t published() const { return seq_; }

 private:
  void on_images(const stereo_image_t& m);
  lcm::LCM& lcm_;
  TrackerNodeConfig cfg_;
  Health health_{"tracker"};
  MessageClock clock_;
  TagDetector det1_, det2_;
  TagPoseEstimator estimator_;
  EpipolarMonitor monitor_;
  std::unique_ptr<Inbox<stereo_image_t>> images_;
  std::int64_t seq_ = 0, health_seq_ = 0, last_health_utime_ = INT64_MIN;
};

}  // namespace vgrip::nodes
