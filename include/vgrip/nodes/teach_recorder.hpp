// Teaching a cell from live traffic (section 3.2): the operator jogs the arm and says when it stands at
// Look (a part at rest under the cameras), at Gb and at Ga; the recorder takes the arm status at those
// moments and, at Look, the mean of the tracker's next few measurements (the pose for (15a), the
// points for (15b)).
#pragma once

#include <lcm/lcm-cpp.hpp>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "vgrip/msgs/channels.hpp"
#include "vgrip/msgs/auth.hpp"
#include "vgrip/runtime/health.hpp"
#include "vgrip/runtime/inbox_fwd.hpp"
#include "vgrip/runtime/order.hpp"
#include "vgrip/nodes/taught_cell.hpp"

namespace vgrip::nodes {

class TeachRecorder {
 public:
  /// X_FC1: camera 1 on the flange (hand-eye); X_FG: the tool. frames: measurements averaged at Look.
  TeachRecorder(lcm::LCM& lcm, const msgs::BusAuth& auth, const msgs::Channels& ch, const Transform& X_FC1,
                const Transform& X_FG, int frames = 10);
  ~TeachRecorder();
  bool has_status() const { return have_status_; }
  /// Look: the arm's pose now, and from now on the next `frames` measurements with a pose.
  void mark_look();
  /// The Look measurement is complete (or gave up: see error()).
  bool look_done() const { return look_frames_ >= frames_; }
  /// Gb and Ga: the TCP where the arm stands now, or a pose given directly (typed from the pendant).
  void mark_gb();
  void mark_ga();
  void mark_gb(const Transform& X_RGb);
  void mark_ga(const Transform& X_RGa);
  /// The cell once Look, Gb and Ga are recorded; nullopt with error() saying what is missing.
  std::optional<TaughtCell> cell() const;
  const std::string& error() const { return error_; }
  const runtime::Health& health() const { return health_; }

 private:
  std::optional<Transform> tcp_now() const;  ///< X_RF * X_FG from the newest arm status
  void on_features(const features_t& m);
  TaughtCell cell_;
  int frames_;
  bool have_status_ = false, have_look_ = false, have_gb_ = false, have_ga_ = false, collecting_ = false;
  Joints q_{};                                 ///< of the newest arm status
  Transform X_RF_ = Transform::Identity();
  int look_frames_ = 0;
  Vec3 t_sum_ = Vec3::Zero();
  Eigen::Vector4d q_sum_ = Eigen::Vector4d::Zero();
  std::map<int, std::pair<Vec3, int>> points_;
  mutable std::string error_;
  runtime::Health health_{"teach"};
  runtime::MessageClock clock_;
  std::unique_ptr<runtime::Inbox<features_t>> features_in_;
  std::unique_ptr<runtime::Inbox<arm_status_t>> status_in_;
};

}  // namespace vgrip::nodes
