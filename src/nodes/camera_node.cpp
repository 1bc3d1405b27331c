#include "vgrip/nodes/camera_node.hpp"

#include <atomic>
#include <cmath>
#include <mutex>
#include <spdlog/spdlog.h>
#include <thread>

#include "vgrip/arm_status_t.hpp"
#include "vgrip/geometry/se3.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"
#include "vgrip/stereo_image_t.hpp"

namespace vgrip::nodes {

namespace {
// Frames a source may have waiting for their partner, and pairs waiting for their arm status: a pairing
// that falls further behind drops the oldest (counted).
constexpr std::size_t kMaxQueued = 8;
}  // namespace

// One source read on a thread of its own into a short queue (the newest kMaxQueued frames).
struct CameraNode::Grabber {
  std::unique_ptr<FrameSource> src;
  std::string name;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::deque<SourceFrame> frames;
  bool ended = false, failed = false;
  std::string error;
  std::int64_t overflow = 0, count = 0, last_frame_steady_us = INT64_MIN;
  // Read by poll() only.
  bool said_done = false, stalled = false;

  void run() {
    while (!stop) {
      std::optional<SourceFrame> f;
      try {
        f = src->next();
      } catch (const std::exception& e) {
        const std::lock_guard<std::mutex> lock(mu);
        failed = true;
        error = e.what();
        return;
      }
      const std::lock_guard<std::mutex> lock(mu);
      if (!f) {
        ended = true;
        return;
      }
      frames.push_back(std::move(*f));
      if (frames.size() > kMaxQueued) frames.pop_front(), ++overflow;
      ++count;
      last_frame_steady_us = runtime::steady_now_us();
    }
  }
};

struct CameraNode::Pair {
  SourceFrame a, b;
  std::int64_t paired_steady_us = 0;
};

CameraNode::CameraNode(lcm::LCM& lcm, const CameraNodeConfig& cfg, std::unique_ptr<FrameSource> source1,
                       std::unique_ptr<FrameSource> source2)
    : lcm_(lcm), cfg_(cfg) {
  if (!source1 || !source2) throw std::invalid_argument("camera node: two sources");
  if (cfg.max_skew_us < 0) throw std::invalid_argument("camera node: max skew must not be negative");
  if (!cfg.eye_to_hand)
    status_in_ = std::make_unique<runtime::Inbox<arm_status_t>>(lcm, cfg.auth, cfg.channels.arm_status(), health_, clock_,
                                                                [this](const arm_status_t& m) { on_status(m); }, cfg.inbox);
  g1_ = std::make_unique<Grabber>();
  g2_ = std::make_unique<Grabber>();
  g1_->src = std::move(source1);
  g2_->src = std::move(source2);
  g1_->name = "camera 1 (" + g1_->src->spec() + ")";
  g2_->name = "camera 2 (" + g2_->src->spec() + ")";
  const auto t0 = std::chrono::steady_clock::now() + std::chrono::milliseconds(20);
  for (Grabber* g : {g1_.get(), g2_.get()}) {
    g->src->start(t0);
    g->last_frame_steady_us = runtime::steady_now_us();
    g->thread = std::thread([g] { g->run(); });
  }
}

CameraNode::~CameraNode() {
  for (Grabber* g : {g1_.get(), g2_.get()}) {
    g->stop = true;
    g->src->interrupt();
  }
  for (Grabber* g : {g1_.get(), g2_.get()})
    if (g->thread.joinable()) g->thread.join();
}

void CameraNode::on_status(const arm_status_t& m) {
  statuses_.push_back({m.utime, msgs::from_lcm(m.X_RF, "X_RF")});
  while (!statuses_.empty() && statuses_.front().utime < m.utime - cfg_.status_history_us) statuses_.pop_front();
}

std::optional<Transform> CameraNode::X_RF_at(std::int64_t utime) const {
  auto it = std::lower_bound(statuses_.begin(), statuses_.end(), utime, [](const Status& s, std::int64_t t) { return s.utime < t; });
  if (it == statuses_.end()) return std::nullopt;
  if (it->utime == utime) return it->X_RF;
  if (it == statuses_.begin()) return std::nullopt;
  const Status& b = *it;
  const Status& a = *(it - 1);
  if (b.utime - a.utime > cfg_.max_status_gap_us) return std::nullopt;
  return interpolate_screw(a.X_RF, b.X_RF, static_cast<double>(utime - a.utime) / static_cast<double>(b.utime - a.utime));
}

void CameraNode::publish(const Pair& p, const Transform& X_RF) {
  stereo_image_t m;
  m.utime = p.a.exposure_us;  // camera 1 is the pair's reference
  m.seq = seq_++;
  msgs::to_lcm(X_RF, m.X_RF);
  m.c1 = msgs::to_lcm(p.a.image, p.a.exposure_us, m.seq);
  m.c2 = msgs::to_lcm(p.b.image, p.b.exposure_us, m.seq);
  msgs::publish(lcm_, cfg_.auth, cfg_.channels.stereo(), m);
}

bool CameraNode::watch_sources(std::int64_t now) {
  bool news = false;
  for (Grabber* g : {g1_.get(), g2_.get()}) {
    bool ended, failed;
    std::string error;
    std::int64_t count, last;
    {
      const std::lock_guard<std::mutex> lock(g->mu);
      ended = g->ended;
      failed = g->failed;
      error = g->error;
      count = g->count;
      last = g->last_frame_steady_us;
    }
    if ((ended || failed) && !g->said_done) {
      g->said_done = true;
      const std::string what = failed ? "source_failed" : "source_ended";
      const std::string detail = g->name + (failed ? " failed: " + error : " ended") + " after " + std::to_string(count) +
                                 " frames (" + std::to_string(seq_) + " pairs published so far); no pair after its last frames";
      health_.event(what, detail, false);
      spdlog::error("camera: {}", detail);
      news = true;
    }
    if (ended || failed) continue;
    const bool stalled = now - last > cfg_.stall_us;
    if (stalled && !g->stalled) {
      const std::string detail = g->name + ": no frame for " + std::to_string((now - last) / 1000) + " ms";
      health_.event("source_stalled", detail, false);
      spdlog::error("camera: {}", detail);
      news = true;
    } else if (!stalled && g->stalled) {
      spdlog::info("camera: {} gives frames again", g->name);
    }
    g->stalled = stalled;
  }
  return news;
}

void CameraNode::poll() {
  const std::int64_t now = runtime::steady_now_us();
  {
    std::scoped_lock lock(g1_->mu, g2_->mu);
    for (Grabber* g : {g1_.get(), g2_.get()})
      for (; g->overflow > 0; --g->overflow) health_.event("unpaired", g->name + ": a frame dropped unpaired (the pairing fell behind)");
    auto& q1 = g1_->frames;
    auto& q2 = g2_->frames;
    while (!q1.empty() && !q2.empty()) {
      const std::int64_t d = q1.front().exposure_us - q2.front().exposure_us;
      if (std::llabs(d) <= cfg_.max_skew_us) {
        pending_.push_back({std::move(q1.front()), std::move(q2.front()), now});
        q1.pop_front();
        q2.pop_front();
        continue;
      }
      Grabber& older = d < 0 ? *g1_ : *g2_;
      health_.event("unpaired", older.name + ": frame " + std::to_string(older.frames.front().index) + " has no partner within " +
                                    std::to_string(cfg_.max_skew_us) + " us (" + std::to_string(std::llabs(d)) + " us apart)");
      older.frames.pop_front();
    }
    // Frames of a source whose partner is gone can never pair.
    for (auto [g, other] : {std::pair{g1_.get(), g2_.get()}, std::pair{g2_.get(), g1_.get()}})
      if (other->ended || other->failed)
        for (; !g->frames.empty(); g->frames.pop_front())
          health_.event("unpaired", g->name + ": frame " + std::to_string(g->frames.front().index) + ": its partner's source is gone");
  }
  while (!pending_.empty()) {
    const Pair& p = pending_.front();
    std::optional<Transform> X_RF = cfg_.eye_to_hand ? std::optional<Transform>(Transform::Identity()) : X_RF_at(p.a.exposure_us);
    if (!X_RF) {
      const bool ahead = statuses_.empty() || statuses_.back().utime < p.a.exposure_us;
      if (ahead && now - p.paired_steady_us < cfg_.status_wait_us && pending_.size() <= kMaxQueued) break;  // its status may come yet
      health_.event("no_arm_status", "pair of exposure " + std::to_string(p.a.exposure_us) + " us: " +
                                         (statuses_.empty() ? std::string("no arm status received")
                                                            : "the arm status (" + std::to_string(statuses_.front().utime) + " to " +
                                                                  std::to_string(statuses_.back().utime) + " us) does not bracket it") +
                                         ": dropped, not extrapolated");
      pending_.pop_front();
      continue;
    }
    publish(p, *X_RF);
    pending_.pop_front();
  }
  // A source's end, failure or stall goes out at once, not at the next second.
  if (watch_sources(now) || last_health_steady_us_ == INT64_MIN || now - last_health_steady_us_ >= 1000000) {
    msgs::publish(lcm_, cfg_.auth, cfg_.channels.health(), health_.to_lcm(realtime_now_us(), health_seq_++));
    last_health_steady_us_ = now;
  }
}

bool CameraNode::finished() const {
  for (Grabber* g : {g1_.get(), g2_.get()}) {
    const std::lock_guard<std::mutex> lock(g->mu);
    if (!(g->ended || g->failed) || !g->frames.empty()) return false;
  }
  return pending_.empty();
}

}  // namespace vgrip::nodes
