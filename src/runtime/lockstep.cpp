#include "vgrip/runtime/lockstep.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "vgrip/msgs/convert.hpp"

namespace vgrip::runtime {

namespace {
using Clock = std::chrono::steady_clock;

// Every vgrip message begins with its 8-byte fingerprint, then utime and seq (big-endian int64).
bool read_header(const void* data, int size, std::int64_t& utime, std::int64_t& seq) {
  if (size < 24) return false;
  const auto* p = static_cast<const std::uint8_t*>(data);
  const auto be64 = [&](int at) {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | p[at + i];
    return static_cast<std::int64_t>(v);
  };
  utime = be64(8);
  seq = be64(16);
  return true;
}
}  // namespace

LockstepAcker::LockstepAcker(lcm::LCM& lcm, const msgs::BusAuth& auth, const msgs::Channels& channels, std::string node,
                             std::string stepping_channel)
    : lcm_(lcm), auth_(auth), ack_channel_(channels.lockstep()), node_(std::move(node)), stepping_(std::move(stepping_channel)) {
  sub_ = lcm_subscribe(lcm_.getUnderlyingLCM(), stepping_.c_str(), &LockstepAcker::on_c_message, this);
}

LockstepAcker::~LockstepAcker() {
  if (sub_) lcm_unsubscribe(lcm_.getUnderlyingLCM(), sub_);
}

void LockstepAcker::on_c_message(const lcm_recv_buf_t* rbuf, const char*, void* self) {
  auto* a = static_cast<LockstepAcker*>(self);
  std::int64_t utime = 0, seq = 0;
  int n = 0;
  std::string detail;
  if (a->auth_.open(a->stepping_, rbuf->data, static_cast<int>(rbuf->data_size), &n, &detail) != msgs::Reject::None) return;
  if (read_header(rbuf->data, n, utime, seq)) a->ack(utime, seq);
}

void LockstepAcker::ack(std::int64_t utime, std::int64_t acked_seq) {
  step_ack_t a;
  a.utime = utime;
  a.seq = seq_++;
  a.node = node_;
  a.channel = stepping_;
  a.acked_seq = acked_seq;
  msgs::publish(lcm_, auth_, ack_channel_, a);
  if (acked_seq >= 0) ++answered_;
}

void LockstepAcker::idle() {
  if (answered_ > 0 || Clock::now() - last_hello_ < std::chrono::milliseconds(500)) return;
  last_hello_ = Clock::now();
  ack(0, -1);
}

std::vector<LockstepPeer> cell_lockstep_peers(const msgs::Channels& channels) {
  return {{"tracker", channels.stereo()}, {"planner", channels.arm_status()}};
}

LockstepGate::LockstepGate(lcm::LCM& lcm, const msgs::BusAuth& auth, const msgs::Channels& channels,
                           std::vector<LockstepPeer> peers, double timeout_s)
    : lcm_(lcm), auth_(auth), channel_(channels.lockstep()), peers_(std::move(peers)), timeout_s_(timeout_s) {
  sub_ = lcm_subscribe(lcm_.getUnderlyingLCM(), channel_.c_str(), &LockstepGate::on_c_message, this);
}

LockstepGate::~LockstepGate() {
  if (sub_) lcm_unsubscribe(lcm_.getUnderlyingLCM(), sub_);
}

void LockstepGate::on_c_message(const lcm_recv_buf_t* rbuf, const char*, void* self) {
  auto* g = static_cast<LockstepGate*>(self);
  g->health_.received();
  step_ack_t a;
  std::string detail;
  int n = 0;
  msgs::Reject r = g->auth_.open(g->channel_, rbuf->data, static_cast<int>(rbuf->data_size), &n, &detail);
  if (r != msgs::Reject::None) return g->health_.reject(r, g->channel_, detail);
  r = msgs::decode(rbuf->data, n, a, msgs::WireLimits{}, &detail);
  if (r != msgs::Reject::None) return g->health_.reject(r, g->channel_, detail);
  auto [it, fresh] = g->answered_.try_emplace({a.node, a.channel}, a.acked_seq);
  if (!fresh) it->second = std::max(it->second, a.acked_seq);
}

bool LockstepGate::wait_for_peers(double timeout_s, const std::function<bool()>& stop) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  const auto all_here = [&] {
    return std::all_of(peers_.begin(), peers_.end(),
                       [&](const LockstepPeer& p) { return answered_.count({p.node, p.channel}) > 0; });
  };
  while (!all_here()) {
    if (Clock::now() >= deadline || (stop && stop())) {
      for (const LockstepPeer& p : peers_)
        if (!answered_.count({p.node, p.channel}))
          spdlog::warn("lockstep: no {} answering {} on {} after {:.0f} s", p.node, p.channel, channel_, timeout_s);
      return false;
    }
    lcm_.handleTimeout(50);
  }
  return true;
}

void LockstepGate::expect(const std::string& channel, std::int64_t seq) {
  for (std::size_t i = 0; i < peers_.size(); ++i)
    if (peers_[i].channel == channel) pending_.emplace_back(i, seq);
}

bool LockstepGate::all_answered() const {
  return std::all_of(pending_.begin(), pending_.end(), [&](const std::pair<std::size_t, std::int64_t>& p) {
    const auto it = answered_.find({peers_[p.first].node, peers_[p.first].channel});
    return it != answered_.end() && it->second >= p.second;
  });
}

bool LockstepGate::wait(const std::function<bool()>& stop) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s_));
  while (lcm_.handleTimeout(0) > 0) {
  }
  while (!all_answered()) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0 || (stop && stop())) {
      if (left <= 0) {
        ++timeouts_;
        for (const auto& [peer, seq] : pending_) {
          const auto it = answered_.find({peers_[peer].node, peers_[peer].channel});
          if (it == answered_.end() || it->second < seq)
            spdlog::warn("lockstep: {} did not answer {} seq {} within {:.1f} s; going on ({} such waits so far)",
                         peers_[peer].node, peers_[peer].channel, seq, timeout_s_, timeouts_);
        }
      }
      pending_.clear();
      return false;
    }
    lcm_.handleTimeout(static_cast<int>(std::min<long long>(left, 50)));
  }
  // What the answers were about (commands, features) came before them from the same sender, so it has
  // been handled already.
  pending_.clear();
  return true;
}

}  // namespace vgrip::runtime
