// What a demo run leaves for a person to look at while it runs: the first camera frames of a tracked
// part with the tracker's and the predictor's overlays, and the overview video of the cell. Private to
// the demo library.
#pragma once

#include <opencv2/videoio.hpp>
#include <optional>
#include <string>

#include "demo_drawing.hpp"
#include "vgrip/nodes/planner_node.hpp"
#include "vgrip/sim/sim_node.hpp"
#include "vgrip/features_t.hpp"
#include "vgrip/stereo_image_t.hpp"

namespace vgrip::demo {

/// Camera 1 | camera 2 of a stereo message as PNG, with the tag corners the tracker found (green), the
/// part's box at the tracked pose (cyan) and the tags' corners where the predictor puts them one camera
/// period on (magenta, `X_RW_next`).
void write_tracked_views(const std::string& path, const sim::SimNodeConfig& sc, const Vec3& part_size, const stereo_image_t& images,
                         const features_t& features, const std::optional<Transform>& X_RW_next);

/// The overview video: the cell from a fixed virtual camera, one frame every 100 ms of simulated time.
class OverviewVideo {
 public:
  /// False when this OpenCV has no mp4 writer; nothing is written then.
  bool open(const std::string& path);
  bool due(double t) const { return writer_.isOpened() && t + 1e-9 >= next_frame_ * 0.1; }
  /// The belt, the parts (the held one green), the arm; with `following` the planner's predicted path of
  /// the part over the next second and its gripper target. `status` is the caption's phase text.
  void frame(double t, const sim::World& world, const sim::SimNodeConfig& sc, const ArmModel& model, const Vec3& part_size,
             const nodes::PlannerNode* following, const std::string& status);
  void close() { writer_.release(); }

 private:
  cv::VideoWriter writer_;
  draw::OverviewCamera view_{640, 480};
  int next_frame_ = 0;
};

}  // namespace vgrip::demo
