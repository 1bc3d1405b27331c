#include "vgrip/rsi/rsi_node.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <spdlog/spdlog.h>
#include <stdexcept>

#include "vgrip/camera/clock.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/rsi/udp.hpp"
#include "vgrip/runtime/inbox.hpp"

namespace vgrip::rsi {

namespace {

std::int64_t steady_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

RsiDriverConfig driver_config(const RsiNodeConfig& cfg) {
  RsiDriverConfig d = cfg.driver;
  d.restart_gap_s = cfg.silence_s;  // the controller's clock says what the node's would: RSI was off
  return d;
}

}  // namespace

void LatencyHistogram::add(double us) {
  const int bin = std::clamp(static_cast<int>(us / kBinUs), 0, kBins);
  ++counts[static_cast<std::size_t>(bin)];
  ++n;
  max_us = std::max(max_us, us);
}

double LatencyHistogram::quantile(double p) const {
  if (n == 0) return 0;
  const std::int64_t want = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(p * static_cast<double>(n))));
  std::int64_t seen = 0;
  for (int b = 0; b <= kBins; ++b)
    if ((seen += counts[static_cast<std::size_t>(b)]) >= want) return b == kBins ? max_us : (b + 1) * kBinUs;
  return max_us;
}

RsiNode::RsiNode(lcm::LCM& lcm, const RsiNodeConfig& cfg)
    : lcm_(lcm),
      cfg_(cfg),
      model_(cfg.geometry, cfg.limits),
      driver_(model_, cfg.X_FG, driver_config(cfg), cfg.envelope),
      socket_(UdpSocket::bound(parse_udp_address(cfg.bind, "--bind", 0), "RSI: " + cfg.bind)),
      start_us_(steady_us()) {
  if (!(cfg.silence_s > 0)) throw std::invalid_argument("RSI: the silence window must be positive");
  if (!cfg.record_path.empty()) record_ = std::make_unique<RsiRecorder>(cfg.record_path, 1e3 * cfg.driver.cycle_s);
  runtime::InboxConfig ic;
  ic.order = runtime::OrderConfig::strict();
  commands_ = std::make_unique<runtime::Inbox<arm_command_t>>(lcm, cfg.auth, cfg.channels.arm_command(), health_, clock_,
                                                            [this](const arm_command_t& m) { on_command(m); }, ic,
                                                            runtime::command_guard(cfg.command_guard, [this] { return now_utime(); }));
}

RsiNode::~RsiNode() = default;

std::int64_t RsiNode::now_utime() const {
  // The cell's clock (what LCM utimes are), so a restarted node's status stays newer than its predecessor's.
  return realtime_now_us();
}

void RsiNode::on_command(const arm_command_t& m) {
  last_command_seq_ = m.seq;
  if (record_) {
    std::string bytes(static_cast<std::size_t>(m.getEncodedSize()), '\0');
    m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    record_->command(steady_us() - start_us_, bytes);
  }
  driver_.submit(msgs::from_lcm(m), m.utime);
  if (m.gripper == arm_command_t::GRIPPER_CLOSE) driver_.set_gripper(true);
  if (m.gripper == arm_command_t::GRIPPER_OPEN) driver_.set_gripper(false);
}

bool RsiNode::spin_once(double timeout_s) {
  pollfd fds[2] = {{socket_.fd(), POLLIN, 0}, {lcm_.getFileno(), POLLIN, 0}};
  const int ms = std::max(0, static_cast<int>(std::lround(timeout_s * 1e3)));
  const int r = ::poll(fds, 2, ms);
  if (r < 0 && errno != EINTR) return false;
  if (r > 0 && (fds[0].revents & POLLIN)) {
    // The answer first: receive, answer, send; only then the bus.
    sockaddr_in from{};
    socklen_t from_len = sizeof from;
    const ssize_t got = ::recvfrom(socket_.fd(), in_.data(), in_.size(), 0, reinterpret_cast<sockaddr*>(&from), &from_len);
    const std::int64_t t0 = steady_us();
    if (got >= 0) {
      const std::int64_t utime = now_utime();
      const std::size_t len = std::min(static_cast<std::size_t>(got), kMaxDatagram + 1);  // one over: refused as too long
      const std::size_t n = driver_.on_datagram(std::string_view(in_.data(), len), out_.data(), out_.size(), utime);
      if (n > 0) ::sendto(socket_.fd(), out_.data(), n, 0, reinterpret_cast<const sockaddr*>(&from), from_len);
      const std::int64_t t1 = steady_us();
      latency_.add(static_cast<double>(t1 - t0));
      if (record_) {  // after the answer is out: the recording never delays it
        record_->datagram(t0 - start_us_, std::string_view(in_.data(), len));
        if (n > 0) record_->answer(t1 - start_us_, std::string_view(out_.data(), n));
      }
      if (!link_up_) spdlog::info("arm: RSI datagrams from the controller: link up");
      link_up_ = true;
      last_datagram_us_ = t0;
      const RsiCycle& c = driver_.last();
      const RsiCounters& k = driver_.counters();
      if (c.held || !c.answered) health_.reject(msgs::Reject::Invalid, "RSI", driver_.last_problem());
      if (c.repeat)
        health_.reject(k.duplicates > seen_.duplicates ? msgs::Reject::Duplicate : msgs::Reject::OutOfOrder, "RSI",
                       "a datagram answered before");
      if (c.not_taken) health_.late();
      if (k.restarts > seen_.restarts) health_.resynced("RSI", driver_.last_problem());  // logged there
      if (k.controller_stops > seen_.controller_stops)
        spdlog::error("arm: RSI: {} late answers in a row by the controller's Delay: it has stopped the motion; "
                      "holding until RSI is on again",
                      cfg_.driver.controller_max_late);
      seen_ = k;
      if (driver_.in_session() && !c.repeat) {
        clock_.advance(utime);
        arm_status_t m{};
        m.utime = utime;
        m.seq = status_seq_++;
        for (int i = 0; i < 6; ++i) m.q[i] = c.q[i], m.qd[i] = c.qd[i];
        msgs::to_lcm(c.X_RF, m.X_RF);
        m.mode = msgs::to_lcm_mode(c.mode);
        m.command_seq = last_command_seq_;
        if (c.has_gripper) {  // the gripper's inputs on the controller, as its datagram gave them
          m.gripper_opening_m = 1e-3 * c.gripper.opening_mm;
          m.gripper_closed = c.gripper.closed;
          m.holding_part = c.gripper.holding;
        }
        msgs::publish(lcm_, cfg_.auth, cfg_.channels.arm_status(), m);
      }
    }
  }
  if (r > 0 && (fds[1].revents & POLLIN)) lcm_.handleTimeout(0);
  const std::int64_t now = steady_us();
  if (link_up_ && now - last_datagram_us_ > static_cast<std::int64_t>(cfg_.silence_s * 1e6)) {
    link_up_ = false;
    ++links_lost_;
    driver_.link_lost();
    if (record_) record_->link_lost(now - start_us_);
    health_.reject(msgs::Reject::Stale, "RSI", "the controller went silent: link lost, the next datagram starts from hold");
    spdlog::warn("arm: no RSI datagram for {} ms: link lost; the next one starts a new session from hold",
                 static_cast<int>(cfg_.silence_s * 1e3));
  }
  if (now - last_health_us_ >= 1000000) {
    msgs::publish(lcm_, cfg_.auth, cfg_.channels.health(), health_.to_lcm(now_utime(), health_seq_++));
    last_health_us_ = now;
    if (record_) record_->flush();
  }
  return true;
}

}  // namespace vgrip::rsi
