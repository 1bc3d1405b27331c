// The RSI arm node with real UDP on 127.0.0.1 against a controller written here from the protocol (it
// sends a datagram, takes the answer's AK as its new axes) and the cell bus over memq: answers carry the
// datagram's IPOC, a signed TRACK command moves the axes, an unsigned one changes nothing, a malformed
// datagram holds, a silent controller loses the link and stops the status.
#include <catch2/catch.hpp>


#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"
#include "vgrip/rsi/rsi_node.hpp"
#include "udp_peer.hpp"

using namespace vgrip;
using namespace vgrip::rsi;

namespace {

constexpr double kDeg = M_PI / 180.0;
const Joints kStart = (Joints() << 10, -80, 100, 0, 40, 0).finished() * kDeg;

/// The controller's end: the tests' UDP peer, with the axes it reports (the start + the last correction).
struct Peer : testing::UdpPeer {
  Joints q_start = kStart, q = kStart;
  std::uint64_t ipoc = 5000;
  SensorAnswer last;
  using UdpPeer::UdpPeer;
  std::string datagram() const {
    RobotDatagram d;
    d.ipoc = ipoc;
    for (int i = 0; i < 6; ++i) d.ai_pos[static_cast<std::size_t>(i)] = q[i] / kDeg;
    char buf[1024];
    return std::string(buf, write_robot(d, buf, sizeof buf));
  }
  /// The answer to the last datagram, if one comes within 50 ms.
  bool receive() { return UdpPeer::receive(last, 50); }
};

}  // namespace

TEST_CASE("node: UDP on 127.0.0.1 and the bus: IPOC echoed, signed commands move, unsigned ones do not, silence loses the link",
          "[rsi]") {
  lcm::LCM lcm("memq://");
  REQUIRE(lcm.good());
  RsiNodeConfig cfg;
  cfg.bind = "127.0.0.1:0";
  const msgs::BusAuth key({msgs::CellKey(std::vector<std::uint8_t>(32, 0x5a))});
  cfg.auth = key;
  RsiNode node(lcm, cfg);
  REQUIRE(node.port() > 0);
  Peer peer(node.port());
  // The planner's side of the bus: arm status in, commands out (signed with the cell key).
  runtime::Health h("test");
  runtime::MessageClock clock;
  std::vector<arm_status_t> status;
  runtime::Inbox<arm_status_t> in(lcm, key, cfg.channels.arm_status(), h, clock, [&](const arm_status_t& m) { status.push_back(m); });
  const auto cycle = [&](const std::string& d = "") {
    peer.send(d.empty() ? peer.datagram() : d);
    node.spin_once(0.05);
    while (lcm.handleTimeout(0) > 0) node.spin_once(0);  // the bus both ways (memq delivers on handle)
    const bool got = peer.receive();
    if (got) {
      CHECK(peer.last.ipoc == peer.ipoc);
      for (int i = 0; i < 6; ++i) peer.q[i] = peer.q_start[i] + peer.last.ak[static_cast<std::size_t>(i)] * kDeg;
    }
    peer.ipoc += 4;
    return got;
  };
  for (int k = 0; k < 10; ++k) REQUIRE(cycle());
  CHECK(node.link_up());
  for (double ak : peer.last.ak) CHECK(ak == 0);
  REQUIRE(status.size() >= 8);
  CHECK((Eigen::Map<const Joints>(status.back().q) - kStart).norm() < 1e-9);
  const std::int64_t arm_utime = status.back().utime;

  // A signed TRACK command 2 cm up from the TCP: the axes move there.
  const ArmModel model;
  ArmCommand up;
  up.mode = ArmMode::Track;
  up.X_RG = model.forward(kStart) * cfg.X_FG;
  up.X_RG.translation().z() += 0.02;
  up.lin = LinLimits{1.5, 6.0, 2.5, 10.0};
  std::int64_t seq = arm_utime;
  for (int k = 0; k < 20; ++k) {
    msgs::publish(lcm, key, cfg.channels.arm_command(), msgs::to_lcm(up, status.back().utime, ++seq));
    REQUIRE(cycle());
  }
  const Transform X = model.forward(peer.q) * cfg.X_FG;
  CHECK(X.translation().z() - (up.X_RG.translation().z() - 0.02) > 0.005);  // on its way up
  // Silence on the command stream stops the motion (TRACK watchdog); at rest after a while.
  for (int k = 0; k < 150; ++k) REQUIRE(cycle());
  CHECK(node.driver().counters().watchdog_stops == 1);
  const Joints rest = peer.q;
  // An unsigned PTP (a host without the key) changes nothing; counted.
  ArmCommand ptp;
  ptp.mode = ArmMode::Ptp;
  ptp.joint_target = true;
  ptp.q = kStart + Joints::Constant(5 * kDeg);
  msgs::publish(lcm, msgs::BusAuth::insecure(), cfg.channels.arm_command(), msgs::to_lcm(ptp, status.back().utime, ++seq));
  for (int k = 0; k < 50; ++k) REQUIRE(cycle());
  CHECK((peer.q - rest).norm() < 1e-12);
  CHECK(node.health().count(msgs::Reject::Unsigned) == 1);
  // A datagram cut short: answered with its IPOC, held.
  const std::string whole = peer.datagram();
  REQUIRE(cycle(whole.substr(0, whole.size() - 6)));
  CHECK(node.driver().counters().malformed == 1);
  // The controller goes silent: link lost, no status while it is, and the node answers again from hold.
  const std::size_t n_status = status.size();
  for (int k = 0; k < 30; ++k) node.spin_once(0.01);
  CHECK_FALSE(node.link_up());
  CHECK(node.links_lost() == 1);
  while (lcm.handleTimeout(0) > 0) {
  }
  CHECK(status.size() == n_status);
  peer.q_start = peer.q;  // RSI switched on again on the controller
  for (int k = 0; k < 5; ++k) REQUIRE(cycle());
  CHECK(node.link_up());
  CHECK(node.driver().counters().sessions == 2);
  for (double ak : peer.last.ak) CHECK(ak == 0);
  // The jaws: a signed HOLD carrying CLOSE sets the gripper's output in the answers; the gripper's inputs in
  // a datagram come back as the status's gripper fields.
  CHECK_FALSE(peer.last.has_grip);
  CHECK_FALSE(status.back().gripper_closed);
  ArmCommand hold;
  hold.mode = ArmMode::Hold;
  arm_command_t close = msgs::to_lcm(hold, status.back().utime, ++seq);
  close.gripper = arm_command_t::GRIPPER_CLOSE;
  msgs::publish(lcm, key, cfg.channels.arm_command(), close);
  for (int k = 0; k < 2; ++k) REQUIRE(cycle());
  CHECK(peer.last.has_grip);
  CHECK(peer.last.grip_close);
  RobotDatagram d;
  REQUIRE(parse_robot(peer.datagram(), d) == ParseError::None);
  d.has_gripper = true;
  d.gripper.closed = d.gripper.holding = true;
  d.gripper.opening_mm = 80;
  char buf[1024];
  REQUIRE(cycle(std::string(buf, write_robot(d, buf, sizeof buf))));
  CHECK(status.back().gripper_closed);
  CHECK(status.back().holding_part);
  CHECK(status.back().gripper_opening_m == Approx(0.08));
  CHECK(node.latency().n == node.driver().counters().answered);
}
