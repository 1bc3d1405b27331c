// A recorded RSI session played back through a fresh arm node: tests/rsi/data/storm_restart.rsirec, made by
// tests/rsi/record_session.sh (`vgrip arm rsi --record` against rsi_peer, a controller's RSI end written from
// the protocol: one signed PTP, the node stopped for 0.12 s on the way so that the controller counted some
// 30 late answers and the node then answered the queued datagrams back to back, and RSI switched off and
// on again within 30 ms, less than the node's silence window). The recorded datagrams go to the node over
// UDP on 127.0.0.1, the recorded command is signed again and put on the bus (memq) where it came. The
// controller's own record is the oracle: its next AIPos shows which answer it took.
#include <catch2/catch.hpp>


#include <chrono>
#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "vgrip/msgs/convert.hpp"
#include "vgrip/rsi/rsi_node.hpp"
#include "vgrip/rsi/rsi_record.hpp"
#include "udp_peer.hpp"

using namespace vgrip;
using namespace vgrip::rsi;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kRound = 1e-4;  // deg: AK and AIPos have 4 decimals on the wire

struct Cycle {
  RobotDatagram d;
  SensorAnswer recorded, replayed;
};

std::int64_t wall_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

TEST_CASE("node: a recorded session with a late-answer storm and a quick RSI restart plays back to the same answers, none a step the controller would refuse",
          "[rsi]") {
  const std::vector<RsiRecordEntry> rec = read_rsi_recording(std::string(VGRIP_RSI_DATA) + "/storm_restart.rsirec");
  lcm::LCM lcm("memq://");
  REQUIRE(lcm.good());
  RsiNodeConfig cfg;
  cfg.bind = "127.0.0.1:0";
  const msgs::BusAuth key({msgs::CellKey(std::vector<std::uint8_t>(32, 0x33))});
  cfg.auth = key;
  // The recording's node ran with the default 0.1 s window; the restart in it is seen from the datagrams
  // (the Delay count starting again), which does not depend on the window. A longer one here keeps a
  // scheduler pause of the test machine from looking like a silent controller.
  cfg.silence_s = 0.5;
  RsiNode node(lcm, cfg);
  const testing::UdpPeer ctl(node.port());  // the controller's end of the replay
  std::vector<Cycle> cycles;
  Joints ptp_goal = Joints::Constant(std::nan(""));
  std::int64_t seq = wall_us(), links_lost_recorded = 0;
  for (const RsiRecordEntry& e : rec) {
    if (e.kind == 'C') {
      arm_command_t c;
      REQUIRE(c.decode(e.bytes.data(), 0, static_cast<int>(e.bytes.size())) == static_cast<int>(e.bytes.size()));
      c.utime = wall_us();  // signed again now: the arm's guard takes commands of this moment only
      c.seq = ++seq;
      if (c.mode == arm_command_t::MODE_PTP) ptp_goal = msgs::from_lcm(c).q;
      msgs::publish(lcm, key, cfg.channels.arm_command(), c);
      while (lcm.handleTimeout(0) > 0) {
      }
    } else if (e.kind == 'D') {
      Cycle c;
      REQUIRE(parse_robot(e.bytes, c.d) == ParseError::None);
      ctl.send(e.bytes);
      REQUIRE(node.spin_once(0.2));
      REQUIRE(ctl.receive(c.replayed, 200));
      while (lcm.handleTimeout(0) > 0) {  // the node's arm status (memq delivers on handle)
      }
      cycles.push_back(c);
    } else if (e.kind == 'A') {
      REQUIRE(!cycles.empty());
      REQUIRE(parse_answer(e.bytes, cycles.back().recorded) == ParseError::None);
    } else if (e.kind == 'L') {
      ++links_lost_recorded;
    }
  }
  REQUIRE(cycles.size() > 400);
  REQUIRE(std::isfinite(ptp_goal[0]));
  // Played back, the node answers as it did live: every IPOC echoed, every AK the same to the wire's 4 decimals.
  int differ = 0;
  for (const Cycle& c : cycles) {
    CHECK(c.replayed.ipoc == c.d.ipoc);
    CHECK(c.recorded.ipoc == c.d.ipoc);
    for (int i = 0; i < 6; ++i) differ += std::abs(c.replayed.ak[static_cast<std::size_t>(i)] - c.recorded.ak[static_cast<std::size_t>(i)]) > kRound;
  }
  CHECK(differ == 0);
  // The controller's record, cycle by cycle: its Delay says which answers came late, its AIPos where the axes
  // are (the start + the correction it took). Every answer it took is a step within each joint's speed from
  // the one it took before, and within its acceleration from the step before (after late cycles: from the
  // step before them, the motion going on at the speed it had), never past the PTP's goal; after the
  // restart, 0 from the axes where RSI came on again.
  const ArmModel model;
  const CorrectionLimits lim = CorrectionLimits::of(model.limits(), cfg.driver.cycle_s);
  Joints q_start, taken = Joints::Zero(), prev_step = Joints::Zero();
  std::int64_t late_answers = 0, restarts = 0, storm_longest = 0, storm = 0;
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    const RobotDatagram& d = cycles[k].d;
    Joints q;
    for (int i = 0; i < 6; ++i) q[i] = d.ai_pos[static_cast<std::size_t>(i)] * kDeg;
    if (k == 0 || d.delay < cycles[k - 1].d.delay) {  // RSI on: the correction is relative to here
      restarts += k > 0;
      q_start = q;
      taken.setZero();
      prev_step.setZero();
      for (double ak : cycles[k].replayed.ak) CHECK(ak == 0);
      continue;
    }
    const bool late = d.delay > cycles[k - 1].d.delay;
    late_answers += late;
    storm = late ? storm + 1 : 0;
    storm_longest = std::max(storm_longest, storm);
    if (!late) {
      Joints ak;
      for (int i = 0; i < 6; ++i) ak[i] = cycles[k - 1].replayed.ak[static_cast<std::size_t>(i)] * kDeg;
      const Joints step = ak - taken;
      CHECK(((step.cwiseAbs() - lim.max_step_rad).array() <= 2 * kRound * kDeg).all());
      CHECK((((step - prev_step).cwiseAbs() - lim.max_step_change_rad).array() <= 2 * kRound * kDeg).all());
      prev_step = step;
      taken = ak;
    }  // else the axes stood still that cycle, and go on at the step they had: prev_step stays
    // The oracle for "taken": the controller's axes are where the correction it took puts them.
    CHECK(((q - (q_start + taken)).cwiseAbs().array() <= 2 * kRound * kDeg).all());
    if (restarts == 0)
      CHECK((((q - q_start).cwiseAbs() - (ptp_goal - q_start).cwiseAbs()).array() <= 2 * kRound * kDeg).all());
  }
  CHECK(storm_longest >= 20);  // the storm is in the recording
  CHECK(restarts == 1);
  CHECK(node.driver().counters().not_taken == late_answers);
  CHECK(node.driver().counters().restarts == 1);
  CHECK(node.driver().counters().sessions == 2);
  CHECK(node.driver().counters().answered == static_cast<std::int64_t>(cycles.size()));
  // At the end of the recording the controller went quiet: the link is lost, here as there.
  CHECK(links_lost_recorded == 1);
  for (int k = 0; k < 70 && node.link_up(); ++k) node.spin_once(0.01);
  CHECK(node.links_lost() == 1);
}
