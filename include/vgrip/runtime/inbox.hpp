// A guarded LCM subscription: every message is structurally checked, decoded, validated, admitted
// (an optional check such as an arm command's authentication) and ordered (duplicate, out-of-order and
// stale messages are dropped) before the handler sees it; whatever goes wrong, including the handler
// throwing, is counted in Health and the node keeps running.
#pragma once

#include <cstdint>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "vgrip/msgs/wire.hpp"
#include "vgrip/runtime/health.hpp"

namespace vgrip::runtime {

/// The node's notion of now: the newest utime it has accepted on any input (time is message time).
struct MessageClock {
  std::int64_t now_utime = INT64_MIN;
  void observe(std::int64_t utime) {
    if (utime > now_utime) now_utime = utime;
  }
};

/// Runs f; anything it throws is counted as Reject::Handler in health (a node's handler catches
/// everything, ARCHITECTURE.md) and logged once.
void run_guarded(Health& health, const std::string& channel, const std::function<void()>& f);

struct InboxConfig {
  msgs::WireLimits limits;
  std::int64_t max_age_us = 0;  ///< > 0: drop messages older than clock - max_age_us as stale
  /// Take a lower seq with a newer utime as the sender restarted (its seq began again). Off where a
  /// replayed message must never pass (arm commands); a sender there keeps seq increasing over restarts.
  bool accept_restarts = false;
};

template <class T>
class Inbox {
 public:
  using Handler = std::function<void(const T&)>;
  /// Runs on every valid message before its seq and utime are looked at (so that a message it turns away,
  /// a forged one with a huge seq say, cannot shut out the ones after it): Reject::None to go on, else the
  /// reason, and *detail what was wrong.
  using Admit = std::function<msgs::Reject(const T&, std::string* detail)>;

  Inbox(lcm::LCM& lcm, const std::string& channel, Health& health, MessageClock& clock, Handler handler,
        InboxConfig cfg = {}, Admit admit = {})
      : lcm_(lcm.getUnderlyingLCM()), channel_(channel), health_(health), clock_(clock), handler_(std::move(handler)),
        cfg_(cfg), admit_(std::move(admit)) {
    // LCM's C API directly: LCM 1.3's C++ untyped subscription misroutes its callback under UBSan, and
    // this way the subscription ends with the inbox instead of outliving it inside lcm::LCM.
    sub_ = lcm_subscribe(lcm_, channel.c_str(), &Inbox::on_c_message, this);
  }
  ~Inbox() {
    if (sub_) lcm_unsubscribe(lcm_, sub_);
  }
  Inbox(const Inbox&) = delete;
  Inbox& operator=(const Inbox&) = delete;
  std::int64_t accepted() const { return accepted_; }
  std::int64_t last_seq() const { return last_seq_; }
  std::int64_t restarts() const { return restarts_; }  ///< times the sender's seq began again

 private:
  static void on_c_message(const lcm_recv_buf_t* rbuf, const char* /*channel*/, void* self) {
    static_cast<Inbox*>(self)->on_message(rbuf->data, static_cast<int>(rbuf->data_size));
  }

  void on_message(const void* data, int size) {
    health_.received();
    T msg;
    std::string detail;
    const msgs::Reject r = msgs::decode(data, size, msg, cfg_.limits, &detail);
    if (r != msgs::Reject::None) return health_.reject(r, channel_, detail);
    if (admit_) {
      const msgs::Reject a = admit_(msg, &detail);
      if (a != msgs::Reject::None) return health_.reject(a, channel_, detail);
    }
    if (have_ && msg.seq == last_seq_)
      return health_.reject(msgs::Reject::Duplicate, channel_, "seq " + std::to_string(msg.seq) + " again");
    // A lower seq with a newer utime is a sender that restarted (its seq began again), not a reordering.
    const bool restarted = cfg_.accept_restarts && have_ && msg.seq < last_seq_ && msg.utime > last_utime_;
    if (have_ && !restarted && (msg.seq < last_seq_ || msg.utime < last_utime_))
      return health_.reject(msgs::Reject::OutOfOrder, channel_,
                            "seq " + std::to_string(msg.seq) + " after " + std::to_string(last_seq_));
    if (restarted) ++restarts_;
    if (cfg_.max_age_us > 0 && clock_.now_utime != INT64_MIN && msg.utime < clock_.now_utime - cfg_.max_age_us) {
      health_.late();
      return health_.reject(msgs::Reject::Stale, channel_,
                            "utime " + std::to_string(msg.utime) + " behind clock " + std::to_string(clock_.now_utime));
    }
    have_ = true;
    last_seq_ = msg.seq;
    last_utime_ = msg.utime;
    clock_.observe(msg.utime);
    ++accepted_;
    run_guarded(health_, channel_, [&] { handler_(msg); });
  }

  lcm_t* lcm_;
  std::string channel_;
  Health& health_;
  MessageClock& clock_;
  Handler handler_;
  InboxConfig cfg_;
  Admit admit_;
  lcm_subscription_t* sub_ = nullptr;
  bool have_ = false;
  std::int64_t last_seq_ = 0, last_utime_ = 0, accepted_ = 0, restarts_ = 0;
};

}  // namespace vgrip::runtime
