// The arm node for a KUKA controller over RSI: one thread polls the RSI socket and the LCM bus. A
// controller datagram is answered first (RsiDriver, no allocation on the way), then the arm's state is
// published as arm_status_t; arm commands come through the same guard as the simulator's (the cell's key,
// the utime window, seq never back). A controller silent for silence_s: the link is lost, reported in
// health, no status goes out; the next datagram starts a new RSI session from hold.
#pragma once

#include <array>
#include <cstdint>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>

#include "vgrip/msgs/auth.hpp"
#include "vgrip/msgs/channels.hpp"
#include "vgrip/runtime/command_guard.hpp"
#include "vgrip/runtime/health.hpp"
#include "vgrip/runtime/inbox_fwd.hpp"
#include "vgrip/runtime/order.hpp"
#include "vgrip/rsi/rsi_driver.hpp"
#include "vgrip/rsi/rsi_record.hpp"
#include "vgrip/rsi/udp.hpp"

namespace vgrip::rsi {

struct RsiNodeConfig {
  std::string bind = "127.0.0.1:49152";  ///< address:port the controller's ETHERNET object sends to (port 0: any free one)
  RsiDriverConfig driver;
  ArmGeometry geometry;
  JointLimits limits = JointLimits::kr60_3();
  Transform X_FG = Transform(Eigen::Translation3d(0, 0, 0.20));  ///< the gripper TCP on the flange
  Envelope envelope;
  msgs::Channels channels;
  msgs::BusAuth auth;  ///< default insecure
  runtime::CommandGuardConfig command_guard;
  double silence_s = 0.1;  ///< no datagram this long: link lost (and IPOCs this far apart: RSI was off between them)
  std::string record_path;  ///< non-empty: every datagram, answer, command and link loss recorded there (rsi_record.hpp)
};

/// Answer latency, receive to send, in 10 us bins up to 10 ms (fixed: nothing allocated per datagram).
struct LatencyHistogram {
  static constexpr int kBins = 1000;
  static constexpr double kBinUs = 10;
  std::array<std::int64_t, kBins + 1> counts{};  ///< the last bin: 10 ms and more
  std::int64_t n = 0;
  double max_us = 0;
  void add(double us);
  /// The upper edge of the bin holding quantile p (0..1), us.
  double quantile(double p) const;
};

class RsiNode {
 public:
  RsiNode(lcm::LCM& lcm, const RsiNodeConfig& cfg);  ///< binds the socket; throws std::runtime_error when it cannot
  ~RsiNode();
  RsiNode(const RsiNode&) = delete;
  RsiNode& operator=(const RsiNode&) = delete;
  /// Waits up to timeout_s for a datagram or a bus message and handles what came; false on a socket error.
  bool spin_once(double timeout_s);
  int port() const { return socket_.port(); }
  const RsiDriver& driver() const { return driver_; }
  const runtime::Health& health() const { return health_; }
  const LatencyHistogram& latency() const { return latency_; }
  bool link_up() const { return link_up_; }
  std::int64_t links_lost() const { return links_lost_; }
  std::int64_t status_published() const { return status_seq_; }

 private:
  void on_command(const arm_command_t& m);
  std::int64_t now_utime() const;
  lcm::LCM& lcm_;
  RsiNodeConfig cfg_;
  ArmModel model_;
  RsiDriver driver_;
  runtime::Health health_{"arm"};
  runtime::MessageClock clock_;
  std::unique_ptr<runtime::Inbox<arm_command_t>> commands_;
  UdpSocket socket_;
  std::array<char, kMaxDatagram + 1> in_{};
  std::array<char, 512> out_{};
  LatencyHistogram latency_;
  RsiCounters seen_;  // the driver's counters at the last datagram: what changed is logged once
  std::unique_ptr<RsiRecorder> record_;
  std::int64_t start_us_ = 0;  // steady clock at construction: the recording's time 0
  bool link_up_ = false;
  std::int64_t links_lost_ = 0, last_datagram_us_ = 0, status_seq_ = 0, health_seq_ = 0, last_health_us_ = 0;
  std::int64_t last_command_seq_ = -1;
};

}  // namespace vgrip::rsi
