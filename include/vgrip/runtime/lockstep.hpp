// Lockstep across processes: the simulator advances only when every node has answered the previous
// step, so a run over UDP multicast is as repeatable as one process over memq://. A node answers each
// message of the channel it steps on (the tracker each stereo pair, the planner each arm status) with a
// step_ack_t on VGRIP_LOCKSTEP, after its own handler has published what it makes of the message: LCM
// runs a channel's handlers in subscription order, and one sender's packets arrive in order, so the
// simulator has the node's outputs before the answer. Answers are sealed like every message, and a node
// answers only messages that are authentic (a forged step cannot make it answer ahead).
#pragma once

#include <lcm/lcm.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/channels.hpp"
#include "vgrip/runtime/health.hpp"

namespace vgrip::runtime {

/// The node's side. Construct it after the node, so that its subscription runs after the node's.
class LockstepAcker {
 public:
  LockstepAcker(lcm::LCM& lcm, const msgs::BusAuth& auth, const msgs::Channels& channels, std::string node,
                std::string stepping_channel);
  ~LockstepAcker();
  LockstepAcker(const LockstepAcker&) = delete;
  LockstepAcker& operator=(const LockstepAcker&) = delete;
  /// Call from the node's loop: until the first message is answered, says "here" twice a second so that
  /// a simulator waiting for its peers can start.
  void idle();
  std::int64_t answered() const { return answered_; }

 private:
  static void on_c_message(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  void ack(std::int64_t utime, std::int64_t acked_seq);
  lcm::LCM& lcm_;
  msgs::BusAuth auth_;
  std::string ack_channel_, node_, stepping_;
  lcm_subscription_t* sub_ = nullptr;
  std::int64_t seq_ = 0, answered_ = 0;
  std::chrono::steady_clock::time_point last_hello_{};
};

struct LockstepPeer {
  std::string node;     ///< as it names itself in step_ack_t
  std::string channel;  ///< the channel it answers
};

/// The cell's peers: a tracker answering stereo pairs, a planner answering arm status.
std::vector<LockstepPeer> cell_lockstep_peers(const msgs::Channels& channels);

/// The simulator's side: after a step, expect() what it published, then wait() for the answers.
class LockstepGate {
 public:
  LockstepGate(lcm::LCM& lcm, const msgs::BusAuth& auth, const msgs::Channels& channels, std::vector<LockstepPeer> peers,
               double timeout_s);
  ~LockstepGate();
  LockstepGate(const LockstepGate&) = delete;
  LockstepGate& operator=(const LockstepGate&) = delete;
  /// Waits until every peer has said it is there (true), or timeout / stop (false).
  bool wait_for_peers(double timeout_s, const std::function<bool()>& stop);
  /// A message published on channel with seq: the peers answering that channel must answer it.
  void expect(const std::string& channel, std::int64_t seq);
  /// Handles LCM until every expected answer is in (true). After the timeout without all of them (a
  /// node died or restarts) it logs which answer is missing, counts it and returns false: the run goes
  /// on and lockstep resumes when the node answers again.
  bool wait(const std::function<bool()>& stop);
  int timeouts() const { return timeouts_; }
  const Health& health() const { return health_; }  ///< the answers received and rejected

 private:
  static void on_c_message(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  bool all_answered() const;
  lcm::LCM& lcm_;
  msgs::BusAuth auth_;
  std::string channel_;
  std::vector<LockstepPeer> peers_;
  double timeout_s_;
  Health health_{"lockstep"};
  lcm_subscription_t* sub_ = nullptr;
  std::map<std::pair<std::string, std::string>, std::int64_t> answered_;  ///< (node, channel) -> newest seq answered
  std::vector<std::pair<std::size_t, std::int64_t>> pending_;            ///< (peer, seq)
  int timeouts_ = 0;
};

}  // namespace vgrip::runtime
