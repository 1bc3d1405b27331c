// A guarded LCM subscription: every message is authenticated (msgs/auth.hpp) before anything else
// reads it, then structurally checked, decoded, validated, admitted (an optional check such as the arm's
// command guard) and ordered (duplicates, older messages and unconfirmed jumps ahead are dropped,
// runtime/order.hpp; a stream's first message waits for the next to follow it) before the handler sees it; whatever goes wrong, including the handler throwing,
// is counted per input in Health and the node keeps running.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <string>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/wire.hpp"
#include "vgrip/runtime/health.hpp"
#include "vgrip/runtime/inbox_config.hpp"
#include "vgrip/runtime/order.hpp"

namespace vgrip::runtime {

/// Runs f; anything it throws is counted as Reject::Handler in health (a node's handler catches
/// everything, ARCHITECTURE.md) and logged once.
void run_guarded(Health& health, const std::string& channel, const std::function<void()>& f);

template <class T>
class Inbox {
 public:
  using Handler = std::function<void(const T&)>;
  /// Runs on every authentic, valid message before its seq and utime are looked at (so that a message it
  /// turns away cannot move the stream): Reject::None to go on, else the reason, and *detail what was wrong.
  using Admit = std::function<msgs::Reject(const T&, std::string* detail)>;

  Inbox(lcm::LCM& lcm, const msgs::BusAuth& auth, const std::string& channel, Health& health, MessageClock& clock,
        Handler handler, InboxConfig cfg = {}, Admit admit = {})
      : lcm_(lcm.getUnderlyingLCM()), auth_(auth), channel_(channel), health_(health), clock_(clock),
        handler_(std::move(handler)), cfg_(std::move(cfg)), admit_(std::move(admit)), order_(cfg_.order) {
    if (!cfg_.steady_us) cfg_.steady_us = steady_now_us;
    health_.input(channel_);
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
  std::int64_t last_seq() const { return order_.last_seq(); }
  std::int64_t resyncs() const { return order_.resyncs(); }  ///< times the stream moved by a confirmed jump or went back

 private:
  static void on_c_message(const lcm_recv_buf_t* rbuf, const char* /*channel*/, void* self) {
    static_cast<Inbox*>(self)->on_message(rbuf->data, static_cast<int>(rbuf->data_size));
  }

  void on_message(const void* data, int size) {
    health_.received();
    std::string detail;
    int n = 0;
    const msgs::Reject a = auth_.open(channel_, data, size, &n, &detail);
    if (a != msgs::Reject::None) return health_.reject(a, channel_, detail);
    T msg;
    const msgs::Reject r = msgs::decode(data, n, msg, cfg_.limits, &detail);
    if (r != msgs::Reject::None) return health_.reject(r, channel_, detail);
    if (admit_) {
      const msgs::Reject ad = admit_(msg, &detail);
      if (ad != msgs::Reject::None) return health_.reject(ad, channel_, detail);
    }
    const std::int64_t steady_us = cfg_.steady_us();
    switch (order_.take(msg.seq, msg.utime, steady_us, &detail)) {
      case StreamOrder::Verdict::Accept: break;
      case StreamOrder::Verdict::Resync:
        health_.resynced(channel_, detail);
        if (order_.went_back()) clock_.reset_to(msg.utime);
        break;
      case StreamOrder::Verdict::Duplicate: return health_.reject(msgs::Reject::Duplicate, channel_, detail);
      case StreamOrder::Verdict::OutOfOrder: return health_.reject(msgs::Reject::OutOfOrder, channel_, detail);
      case StreamOrder::Verdict::Held: return health_.reject(msgs::Reject::Held, channel_, detail);
      case StreamOrder::Verdict::Starting: return;  // the stream's first message: normal, not counted
    }
    if (cfg_.max_age_us > 0 && clock_.started() && msg.utime < saturating_sub(clock_.now(), cfg_.max_age_us)) {
      health_.late();
      return health_.reject(msgs::Reject::Stale, channel_,
                            "utime " + std::to_string(msg.utime) + " behind clock " + std::to_string(clock_.now()));
    }
    clock_.advance(msg.utime);
    health_.accepted(channel_, msg.utime, steady_us);
    ++accepted_;
    run_guarded(health_, channel_, [&] { handler_(msg); });
  }

  lcm_t* lcm_;
  msgs::BusAuth auth_;
  std::string channel_;
  Health& health_;
  MessageClock& clock_;
  Handler handler_;
  InboxConfig cfg_;
  Admit admit_;
  StreamOrder order_;
  lcm_subscription_t* sub_ = nullptr;
  std::int64_t accepted_ = 0;
};

}  // namespace vgrip::runtime
