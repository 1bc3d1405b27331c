// The viewer's two halves joined: a tap that feeds a bus's messages into a Scene (live, stamped with the
// cell's clock), and a cast that serves the scene to the pages, the cell first wherever it changed.
// `vgrip view --lcm-url` and `vgrip demo conveyor --view` run on these.
#pragma once

#include <lcm/lcm.h>

#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "vgrip/view/scene.hpp"
#include "vgrip/view/server.hpp"

namespace vgrip::view {

/// Subscribes to the channels a Scene draws; a message that throws is logged, never fatal.
class BusTap {
 public:
  BusTap(lcm::LCM& lcm, Scene& scene, const msgs::Channels& channels);
  ~BusTap();  ///< unsubscribes, unless release() said the bus is gone
  /// The bus went away with its subscriptions (a demo's bus ends with its run): nothing to unsubscribe.
  void release() { subs_.clear(); }
  BusTap(const BusTap&) = delete;
  BusTap& operator=(const BusTap&) = delete;

 private:
  // LCM's C subscription (lcm-cpp 1.3's untyped member-function one trips UBSan's vptr check).
  static void on_c_message(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  lcm::LCM& lcm_;
  Scene& scene_;
  std::vector<lcm_subscription_t*> subs_;
};

/// Sends the scene to the server's pages: frame(t) sends the cell again when it changed (the planner's
/// cell_t came, changed or went) and the pictures when they changed, then the frame at t.
class SceneCast {
 public:
  SceneCast(const Scene& scene, ViewServer& server);
  void frame(double t_s);
  /// The cell came from the bus (first time: the caller may say so).
  bool cell_from_bus() const { return scene_.cell_from_bus(); }

 private:
  const Scene& scene_;
  ViewServer& server_;
  std::int64_t revision_, picture_revision_;
  std::string sent_;
};

}  // namespace vgrip::view
