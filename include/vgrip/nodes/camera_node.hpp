// The camera node for a real cell: two sources (V4L2, GStreamer, or recordings played at a rate) paired
// into stereo_image_t by exposure time, no more than max_skew apart (a frame without its partner is
// counted and dropped), each pair given X_RF at its exposure interpolated on SE(3) from the arm_status_t
// stream (refused, not extrapolated, when the stream does not bracket it; eye-to-hand: cameras fixed in
// the cell, X_RF the identity). Images go out raw: undistortion is the tracker's. A source that ends,
// stalls or fails is said in health_t and the log; the node then publishes no pair, its seq kept.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>

#include "vgrip/geometry/transform.hpp"
#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/channels.hpp"
#include "vgrip/runtime/health.hpp"
#include "vgrip/runtime/inbox_config.hpp"
#include "vgrip/runtime/inbox_fwd.hpp"
#include "vgrip/runtime/order.hpp"
#include "vgrip/vision/frame_source.hpp"

namespace vgrip {
class arm_status_t;
}

namespace vgrip::nodes {

struct CameraNodeConfig {
  msgs::Channels channels;
  msgs::BusAuth auth;                      ///< seals the pairs and health, checks the arm status
  std::int64_t max_skew_us = 5000;         ///< the two exposures of a pair at most this far apart
  bool eye_to_hand = false;                ///< cameras fixed in the cell: no arm status, X_RF = identity
  std::int64_t status_wait_us = 50000;     ///< a pair waits this long (wall) for a status after its exposure
  std::int64_t status_history_us = 2000000;  ///< arm status kept to interpolate in
  std::int64_t max_status_gap_us = 100000;   ///< two statuses further apart than this bracket nothing
  std::int64_t stall_us = 1000000;         ///< a source silent this long is stalled (said once a silence)
  runtime::InboxConfig inbox;
};

class CameraNode {
 public:
  /// Starts a thread per source; both recordings are started on the same clock.
  CameraNode(lcm::LCM& lcm, const CameraNodeConfig& cfg, std::unique_ptr<FrameSource> source1, std::unique_ptr<FrameSource> source2);
  ~CameraNode();  ///< stops and joins the sources' threads
  CameraNode(const CameraNode&) = delete;
  CameraNode& operator=(const CameraNode&) = delete;
  /// On the LCM thread, often (every few ms): pairs the frames come so far, stamps and publishes them;
  /// health once a second of wall time.
  void poll();
  std::int64_t published() const { return seq_; }
  const runtime::Health& health() const { return health_; }
  /// Both sources have ended or failed, and every pair they gave is out or dropped.
  bool finished() const;

 private:
  struct Grabber;
  struct Pair;
  void on_status(const arm_status_t& m);
  /// X_RF at utime from the statuses around it; nullopt when they do not bracket it.
  std::optional<Transform> X_RF_at(std::int64_t utime) const;
  void publish(const Pair& p, const Transform& X_RF);
  /// Says a source's end, failure or stall (health, log) once; true when it said something new.
  bool watch_sources(std::int64_t steady_us);
  lcm::LCM& lcm_;
  CameraNodeConfig cfg_;
  runtime::Health health_{"camera"};
  runtime::MessageClock clock_;
  std::unique_ptr<runtime::Inbox<arm_status_t>> status_in_;
  struct Status {
    std::int64_t utime;
    Transform X_RF;
  };
  std::deque<Status> statuses_;
  std::unique_ptr<Grabber> g1_, g2_;
  std::deque<Pair> pending_;
  std::int64_t seq_ = 0, health_seq_ = 0, last_health_steady_us_ = INT64_MIN;
};

}  // namespace vgrip::nodes
