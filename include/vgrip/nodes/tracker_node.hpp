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
  TagDetectorConfig detector;
  TagPoseConfig pose;
  EpipolarMonitorConfig epipolar;
  msgs::Channels channels;
  std::int64_t max_image_age_us = 200000;  ///< older images than this behind the newest are dropped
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
