#include "vgrip/view/live.hpp"

#include <spdlog/spdlog.h>

#include "vgrip/camera/clock.hpp"

namespace vgrip::view {

BusTap::BusTap(lcm::LCM& lcm, Scene& scene, const msgs::Channels& ch) : lcm_(lcm), scene_(scene) {
  for (const std::string& c : {ch.arm_status(), ch.arm_command(), ch.features(), ch.grip_status(), ch.sim_truth(), ch.conveyor(), ch.health(), ch.cell(), ch.stereo()})
    subs_.push_back(lcm_subscribe(lcm_.getUnderlyingLCM(), c.c_str(), &BusTap::on_c_message, this));
}

BusTap::~BusTap() {
  for (lcm_subscription_t* s : subs_) lcm_unsubscribe(lcm_.getUnderlyingLCM(), s);
}

void BusTap::on_c_message(const lcm_recv_buf_t* rbuf, const char* channel, void* self) {
  auto* tap = static_cast<BusTap*>(self);
  try {
    tap->scene_.take(channel, rbuf->data, static_cast<int>(rbuf->data_size), realtime_now_us());
  } catch (const std::exception& e) {
    spdlog::warn("view: a message on {}: {}", channel, e.what());
  }
}

SceneCast::SceneCast(const Scene& scene, ViewServer& server)
    : scene_(scene), server_(server), revision_(scene.cell_revision()), picture_revision_(scene.picture_revision()),
      sent_(cell_json(scene.cell())) {
  server_.set_cell(sent_);
}

void SceneCast::frame(double t_s) {
  if (scene_.cell_revision() != revision_) {
    revision_ = scene_.cell_revision();
    std::string j = cell_json(scene_.cell());
    if (j != sent_) server_.set_cell(sent_ = std::move(j));
  }
  if (scene_.picture_revision() != picture_revision_) {
    picture_revision_ = scene_.picture_revision();
    server_.set_pictures(scene_.pictures_json());
  }
  server_.broadcast(scene_.frame_json(t_s));
}

}  // namespace vgrip::view
