// The planner's state machine over memq, driven by a script: features_t of a part riding a belt (exact
// measurements) and the arm_status_t of an arm that executes each command at once (PTP and STOP end at
// the next sample, TRACK puts the TCP on its target). Every transition is checked, at 100, 250 and 500 Hz
// arm status, and the turn the planner feeds forward must be the turn it commands at every rate.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <lcm/lcm-cpp.hpp>
#include <vector>

#include "vgrip/arm_command_t.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/msgs/wire.hpp"
#include "vgrip/nodes/planner_node.hpp"
#include "vgrip/runtime/inbox.hpp"

using namespace vgrip;
using State = nodes::PlannerNode::State;

namespace {

const Vec3 kGripPoint_W(0, 0, 0);  // the jaws close on the part's centre
const std::vector<Vec3> kPoints_W = {{0.03, 0.02, 0.03}, {-0.03, 0.02, 0.03}, {-0.03, -0.02, 0.03}, {0.03, -0.02, 0.03}};

struct Script {
  double status_hz = 250;
  double belt_mps = 0.1;
  double part_yaw_rad = 0.3;    ///< the part turned on the belt against the taught one: the grip turns with it
  double appear_s = 0.3;        ///< features of the part from then on
  double start_y_m = -0.05;     ///< where the part is along the belt (y of R) then, against the taught part
  double gap_start_s = -1;      ///< features withheld from then ...
  double gap_s = 0;             ///< ... this long
  double duration_s = 6;
  bool jaws_miss = false;       ///< the jaws shut on nothing, wherever they close
  bool start_at_ga = false;     ///< the planner (re)starts with the arm at rest at the taught Ga, jaws open
  double start_turn_rad = 0;    ///< ... the gripper turned about the vertical by this there (a part turned on the belt)
  double gb_shift_y_m = 0;      ///< the taught Gb this far along y from above Ga: an approach that slants
  bool track_refused = false;   ///< the arm takes TRACK commands but does not move (a target it refuses)
  bool lift_refused = false;    ///< the same once the jaws have closed (a lift target it refuses)
  bool encoder = false;         ///< the belt's encoder (conveyor_t) published before each arm status
  double belt_step_at_grip = 1; ///< the belt's speed multiplied by this when the planner enters GRIP
  enum class EncoderFault { None, Jump, Silent, Malformed } encoder_fault = EncoderFault::None;
  std::int64_t encoder_lead_us = 0;  ///< each encoder sample stamped this much later than the arm status after it
  double encoder_fault_s = -1;  ///< from then on: counts 1 m further on, no samples, or a scale of 0
  bool point0_every_other = false;    ///< feature 0 in every second measurement only (a corner lost now and then)
  double two_features_until_s = -1;   ///< features 2 and 3 outside camera 2's view until then (a part entering it)
  double turn_in_grip_fraction = -1;  ///< >= 0: the planner's turn_in_grip_fraction
  /// Identical parts: the tracker names the part track own_track_id (0: names none), own_track_after_gap
  /// after the gap (the tracker lost it for longer than it bridges); a part neighbour_behind_m upstream,
  /// from neighbour_from_s on, is track 1 and comes first in each pair (0: no neighbour).
  int own_track_id = 0, own_track_after_gap = -1;
  double neighbour_behind_m = 0, neighbour_from_s = 0;
  /// The measurements (pose and features) lifted this far and tilted this much about R's x through the part's
  /// centre, while the part lies flat on the belt: vision's error in height and tilt.
  double bias_lift_m = 0, bias_tilt_rad = 0;
  bool teach_biased = false;  ///< the same error in what was measured at teaching (X_C1W, p_C1)
  bool rest_plane = false;  ///< the planner keeps the part on the belt's plane (rest_normal_R = z of R)
  double slip_mps = 0;      ///< the part moves on the belt along y at this speed (the encoder shows only the belt)
  double max_residual_extrapolation_s = -1;  ///< >= 0: the planner's
};

struct Run {
  std::vector<State> states;                          ///< every state entered, in order (the first included)
  std::vector<std::int64_t> state_utimes;             ///< the arm status utime each was entered at
  std::vector<std::pair<std::int64_t, arm_command_t>> track;  ///< TRACK commands with the status utime they answer
  std::vector<arm_command_t> one_shots;               ///< PTP, STOP, HOLD commands
  std::vector<nodes::GraspEvent> grasps;
  Transform X_RGa_true_at_close = Transform::Identity();
  bool held = false;
  std::int64_t refused = 0, holds = 0;
  std::int64_t encoder_jumps = 0, encoder_lost = 0, rejected = 0, off_plane = 0;
  std::optional<grip_status_t> last_track_status;  ///< the planner's last grip status in TRACK
  int first_track_id = -1;                         ///< the tracker's instance the planner followed in its first TRACK
  int paths_outside_following = 0;                 ///< grip statuses with a path outside TRACK and GRIP
};

/// The taught cell: Look above the belt, flange pointing down, camera 1 and the tool on the flange's z;
/// Gb 5 cm below the TCP at Look, Ga at the part's centre; the part at rest under the cameras.
struct Cell {
  ArmModel arm;
  nodes::TaughtCell taught;
  Transform X_RW_look;
  Cell() {
    Transform X_RF_look = make_transform(rotation_from_euler_zyx({0, 0, M_PI}), Vec3(1.2, 0.0, 1.0));
    const IkResult ik = arm.inverse(X_RF_look, ArmModel::home());
    REQUIRE(ik.ok());
    taught.q_look = ik.q;
    taught.X_RF_look = arm.forward(ik.q);
    taught.X_FC1 = make_transform(Mat3::Identity(), Vec3(0.1, 0, 0.05));
    taught.X_FG = make_transform(Mat3::Identity(), Vec3(0, 0, 0.2));
    X_RW_look = make_transform(Mat3::Identity(), Vec3(1.2, 0.0, 0.5));
    const Transform X_RG_look = taught.X_RF_look * taught.X_FG;
    taught.X_RGb = X_RG_look;
    taught.X_RGb.translation().z() -= 0.05;
    taught.X_RGa = X_RG_look;
    taught.X_RGa.translation() = X_RW_look * kGripPoint_W;
    taught.X_C1W = (taught.X_RF_look * taught.X_FC1).inverse() * X_RW_look;
    for (int i = 0; i < 4; ++i) {
      taught.point_ids.push_back(i);
      taught.p_C1.push_back(taught.X_C1W * kPoints_W[i]);
    }
    taught.symmetry = 2;
  }
  nodes::PlannerNodeConfig config(nodes::GripMethod method) const {
    nodes::PlannerNodeConfig pc;
    pc.taught = taught;
    pc.method = method;
    pc.q_place = taught.q_look;
    pc.q_place[0] -= 1.2;
    pc.auth = msgs::BusAuth({msgs::CellKey(std::vector<std::uint8_t>(32, 0x31))});  // a signed cell, as in a plant
    return pc;
  }
};

/// The scripted arm: executes each command the moment it arrives.
struct ScriptArm {
  const Cell& cell;
  Joints q;
  Transform X_RF;
  std::int8_t mode = arm_command_t::MODE_HOLD;
  std::int64_t command_seq = -1;
  bool closed = false, holding = false;
  std::function<Transform()> part_now;  // the part's true pose now
  Run* run = nullptr;
  std::int64_t answering_utime = 0;
  bool miss = false;  // the jaws shut on nothing
  bool track_refused = false, lift_refused = false;
  void on_command(const arm_command_t& m) {
    command_seq = m.seq;
    if (m.mode == arm_command_t::MODE_TRACK) {
      run->track.emplace_back(answering_utime, m);
      if (track_refused || (lift_refused && closed)) return;
      const IkResult ik = cell.arm.inverse(msgs::from_lcm(m.X_RG, "X_RG") * cell.taught.X_FG.inverse(), q);
      REQUIRE(ik.ok());
      q = ik.q;
      X_RF = cell.arm.forward(q);  // what an arm reports: its kinematics at its joints
      mode = arm_command_t::MODE_TRACK;
    } else {
      run->one_shots.push_back(m);
      if (m.mode == arm_command_t::MODE_PTP) {
        REQUIRE(static_cast<int>(m.target_kind) == static_cast<int>(arm_command_t::TARGET_JOINTS));
        q = Eigen::Map<const Joints>(m.q);
        X_RF = cell.arm.forward(q);
      }
      mode = arm_command_t::MODE_HOLD;
    }
    if (m.gripper == arm_command_t::GRIPPER_CLOSE && !closed) {
      closed = true;
      const Transform X_RG = X_RF * cell.taught.X_FG;
      const Transform X_RW = part_now();
      holding = !miss && (X_RG.translation() - X_RW * kGripPoint_W).norm() < 0.005;
      run->held = holding;
      run->X_RGa_true_at_close = make_transform(X_RG.linear(), X_RW * kGripPoint_W);
    } else if (m.gripper == arm_command_t::GRIPPER_OPEN) {
      closed = holding = false;
    }
  }
  arm_status_t status(std::int64_t utime, std::int64_t seq) const {
    arm_status_t s{};
    s.utime = utime;
    s.seq = seq;
    for (int i = 0; i < 6; ++i) s.q[i] = q[i];
    msgs::to_lcm(X_RF, s.X_RF);
    s.gripper_opening_m = closed ? 0.08 : 0.15;
    s.gripper_closed = closed;
    s.holding_part = holding;
    s.mode = mode;
    s.command_seq = command_seq;
    return s;
  }
};

/// Vision's error of the script: the part lifted by bias_lift_m and tilted by bias_tilt_rad about R's x
/// through its centre.
Transform measured(const Script& sc, const Transform& X_RW_true) {
  const Vec3 c = X_RW_true.translation();
  const Mat3 tilt = rotation_exp(Vec3(sc.bias_tilt_rad, 0, 0));
  return make_transform(tilt, c + Vec3(0, 0, sc.bias_lift_m) - tilt * c) * X_RW_true;
}

Run run_cell(const Script& sc, nodes::GripMethod method = nodes::GripMethod::Exterior15a) {
  Cell cell;
  cell.taught.X_RGb.translation().y() += sc.gb_shift_y_m;
  if (sc.teach_biased) {
    cell.taught.X_C1W = (cell.taught.X_RF_look * cell.taught.X_FC1).inverse() * measured(sc, cell.X_RW_look);
    for (int i = 0; i < 4; ++i) cell.taught.p_C1[static_cast<std::size_t>(i)] = cell.taught.X_C1W * kPoints_W[i];
  }
  lcm::LCM lcm("memq://");
  nodes::PlannerNodeConfig pc = cell.config(method);
  if (sc.turn_in_grip_fraction >= 0) pc.turn_in_grip_fraction = sc.turn_in_grip_fraction;
  if (sc.rest_plane) pc.rest_normal_R = Vec3::UnitZ();
  if (sc.max_residual_extrapolation_s >= 0) pc.max_residual_extrapolation_s = sc.max_residual_extrapolation_s;
  nodes::PlannerNode planner(lcm, pc);
  Run run;
  ScriptArm arm{cell, cell.taught.q_look, cell.taught.X_RF_look, arm_command_t::MODE_HOLD, -1, false, false, {}, &run, 0, sc.jaws_miss};
  arm.track_refused = sc.track_refused;
  arm.lift_refused = sc.lift_refused;
  if (sc.start_at_ga) {
    const Transform X_RG0 = make_transform(rotation_exp(Vec3(0, 0, sc.start_turn_rad)) * cell.taught.X_RGa.linear(),
                                           cell.taught.X_RGa.translation());
    const IkResult ik = cell.arm.inverse(X_RG0 * cell.taught.X_FG.inverse(), cell.taught.q_look);
    REQUIRE(ik.ok());
    arm.q = ik.q;
    arm.X_RF = cell.arm.forward(ik.q);
  }
  const Transform X_RW0 = make_transform(rotation_from_euler_zyx({sc.part_yaw_rad, 0, 0}), Vec3(1.2, sc.start_y_m, 0.5));
  double t = 0, travel = 0, speed = sc.belt_mps;  // the belt (and the part on it, from appear_s) along y
  arm.part_now = [&] {
    Transform X = X_RW0;
    X.translation().y() += travel + sc.slip_mps * std::max(0.0, t - sc.appear_s);
    return X;
  };
  runtime::Health health("arm");
  runtime::MessageClock clock;
  runtime::InboxConfig strict;  // as the arm side takes commands: never a lower seq
  strict.order = runtime::OrderConfig::strict();
  runtime::Inbox<arm_command_t> commands(lcm, pc.auth, pc.channels.arm_command(), health, clock,
                                         [&](const arm_command_t& m) { arm.on_command(m); }, strict);
  runtime::Inbox<grip_status_t> statuses(lcm, pc.auth, pc.channels.grip_status(), health, clock, [&](const grip_status_t& m) {
    if (m.phase == grip_status_t::PHASE_TRACK) run.last_track_status = m;
    else if (m.phase != grip_status_t::PHASE_GRIP && m.num_path > 0) ++run.paths_outside_following;
  });
  const auto pump = [&] {
    while (lcm.handleTimeout(0) > 0) {
    }
  };
  const std::int64_t dt_us = std::llround(1e6 / sc.status_hz), frame_us = 33333;
  std::int64_t next_frame_us = 0, status_seq = 0, features_seq = 0;
  run.states.push_back(planner.state());
  run.state_utimes.push_back(0);
  std::int64_t conveyor_seq = 0;
  for (std::int64_t utime = 1000000; utime < 1000000 + std::llround(sc.duration_s * 1e6); utime += dt_us) {
    const double t_prev = t;
    t = static_cast<double>(utime - 1000000) / 1e6;
    if (planner.state() == State::Grip && speed == sc.belt_mps) speed = sc.belt_mps * sc.belt_step_at_grip;
    if (t > sc.appear_s) travel += speed * (t - std::max(t_prev, sc.appear_s));
    if (utime >= next_frame_us && sc.neighbour_behind_m > 0 && t >= sc.neighbour_from_s) {  // the neighbour first
      features_t f{};
      f.utime = utime;
      f.seq = features_seq++;
      f.images_seq = f.seq;
      msgs::to_lcm(arm.X_RF, f.X_RF);
      f.status = features_t::STATUS_OK;
      f.has_pose = true;
      f.quality = 1.0;
      f.track_id = 1;
      f.num_tracks = 2;
      const Transform X_C1W = (arm.X_RF * cell.taught.X_FC1).inverse() * Eigen::Translation3d(0, -sc.neighbour_behind_m, 0) * arm.part_now();
      msgs::to_lcm(X_C1W, f.X_C1W);
      for (int i = 0; i < 4; ++i) {
        feature_t p{};
        p.id = i;
        p.seen_c1 = p.seen_c2 = true;
        const Vec3 p_C1 = X_C1W * kPoints_W[i];
        for (int k = 0; k < 3; ++k) p.p_C1[k] = p_C1[k];
        f.features.push_back(p);
      }
      f.num_features = 4;
      msgs::publish(lcm, pc.auth, pc.channels.features(), f);
      pump();
    }
    if (utime >= next_frame_us) {  // a stereo pair's features, exposed now, with the flange pose now
      next_frame_us = utime + frame_us;
      features_t f{};
      f.utime = utime;
      f.seq = features_seq++;
      f.images_seq = f.seq;
      msgs::to_lcm(arm.X_RF, f.X_RF);
      const bool in_gap = sc.gap_start_s >= 0 && t >= sc.gap_start_s && t < sc.gap_start_s + sc.gap_s;
      const bool visible = t >= sc.appear_s && !arm.holding && !run.held && !in_gap;
      f.status = visible ? +features_t::STATUS_OK : +features_t::STATUS_NO_OBJECT;
      f.has_pose = visible;
      f.quality = visible ? 1.0 : 0.0;
      const bool after_gap = sc.gap_start_s >= 0 && t >= sc.gap_start_s + sc.gap_s && sc.own_track_after_gap >= 0;
      f.track_id = visible ? (after_gap ? sc.own_track_after_gap : sc.own_track_id) : 0;
      f.num_tracks = f.track_id > 0 ? 1 + (sc.neighbour_behind_m > 0 && t >= sc.neighbour_from_s) : 0;
      const Transform X_C1W = (arm.X_RF * cell.taught.X_FC1).inverse() * measured(sc, arm.part_now());
      msgs::to_lcm(visible ? X_C1W : Transform::Identity(), f.X_C1W);
      if (visible) {
        for (int i = 0; i < 4; ++i) {
          if (i == 0 && sc.point0_every_other && f.seq % 2) continue;
          feature_t p{};
          p.id = i;
          p.seen_c1 = true;
          p.seen_c2 = !(i >= 2 && t < sc.two_features_until_s);
          const Vec3 p_C1 = X_C1W * kPoints_W[i];
          for (int k = 0; k < 3; ++k) p.p_C1[k] = p_C1[k];
          f.features.push_back(p);
        }
      }
      f.num_features = static_cast<std::int32_t>(f.features.size());
      msgs::publish(lcm, pc.auth, pc.channels.features(), f);
      pump();
    }
    const bool faulty = sc.encoder_fault_s >= 0 && t >= sc.encoder_fault_s;
    if (sc.encoder && !(faulty && sc.encoder_fault == Script::EncoderFault::Silent)) {
      conveyor_t e{};
      e.utime = utime + sc.encoder_lead_us;
      e.seq = conveyor_seq++;
      e.counts_per_m = faulty && sc.encoder_fault == Script::EncoderFault::Malformed ? 0.0 : 20000.0;
      e.position_counts = 7000000000000 + static_cast<std::int64_t>(std::floor(travel * 20000)) +
                          (faulty && sc.encoder_fault == Script::EncoderFault::Jump ? 20000 : 0);
      e.direction_R[1] = 1;
      msgs::publish(lcm, pc.auth, pc.channels.conveyor(), e);
      pump();
    }
    arm.answering_utime = utime;
    msgs::publish(lcm, pc.auth, pc.channels.arm_status(), arm.status(utime, status_seq++));
    pump();
    if (planner.state() != run.states.back()) {
      if (planner.state() == State::Track && run.first_track_id < 0) run.first_track_id = planner.track_id();
      run.states.push_back(planner.state());
      run.state_utimes.push_back(utime);
    }
  }
  run.grasps = planner.grasps();
  run.refused = planner.refused();
  run.holds = planner.watchdog_holds();
  run.encoder_jumps = planner.health().event_count("encoder_jump");
  run.encoder_lost = planner.health().event_count("encoder_lost");
  run.rejected = planner.health().rejected_count();
  run.off_plane = planner.off_plane();
  CHECK(run.off_plane == planner.health().event_count("part_off_plane"));
  if (sc.encoder_fault != Script::EncoderFault::Malformed) CHECK(run.rejected == 0);
  CHECK(health.rejected_count() == 0);  // every command the arm got was authentic and in order
  return run;
}

std::string names(const std::vector<State>& v) {
  std::string s;
  for (State x : v) s += std::string(s.empty() ? "" : " ") + nodes::to_string(x);
  return s;
}

const std::vector<State> kCycle = {State::LookStart, State::LookMoving, State::Search,       State::Track,
                                   State::Grip,      State::Closing,    State::Lift,         State::LiftStopping,
                                   State::ToPlace,   State::Release,    State::LookStart,    State::LookMoving,
                                   State::Search};

}  // namespace

TEST_CASE("planner: one part through every state, Look to Look, at 100, 250 and 500 Hz arm status, both loop equations",
          "[nodes]") {
  for (const double hz : {100.0, 250.0, 500.0}) {
    for (const auto method : {nodes::GripMethod::Exterior15a, nodes::GripMethod::Relative15b}) {
      Script sc;
      sc.status_hz = hz;
      const Run r = run_cell(sc, method);
      INFO(hz << " Hz, (" << nodes::to_string(method) << "): " << names(r.states));
      CHECK(names(r.states) == names(kCycle));
      REQUIRE(r.grasps.size() == 1);
      CHECK(r.grasps[0].held);
      CHECK(r.held);
      // The jaws closed where the part really was: exact features, an arm on its target.
      CHECK((r.grasps[0].X_RG_target.translation() - r.X_RGa_true_at_close.translation()).norm() < 2e-3);
      // The grip turned by the part's yaw on the belt (its symmetric twin is further away).
      const Vec3 x_G = r.grasps[0].X_RG_target.linear().col(0);
      CHECK(std::abs(std::atan2(x_G.y(), x_G.x())) == Approx(0.3).margin(0.01));
      CHECK(r.refused == 0);
      CHECK(r.holds == 0);
    }
  }
}

TEST_CASE("planner: with the conveyor's encoder a belt that speeds up or slows by 30 % as the blind approach starts is gripped, "
          "without it the jaws close off the part",
          "[nodes]") {
  for (const auto method : {nodes::GripMethod::Exterior15a, nodes::GripMethod::Relative15b})
    for (const double step : {1.3, 0.7}) {
      Script sc;
      sc.belt_mps = 0.3;
      sc.belt_step_at_grip = step;
      sc.encoder = true;
      const Run with = run_cell(sc, method);
      sc.encoder = false;
      const Run without = run_cell(sc, method);
      INFO("(" << nodes::to_string(method) << ") step x" << step << ": " << names(with.states));
      REQUIRE(with.grasps.size() == 1);
      const double err_with = (with.grasps[0].X_RG_target.translation() - with.X_RGa_true_at_close.translation()).norm();
      INFO("with the encoder " << err_with * 1e3 << " mm from the part");
      CHECK(with.held);
      CHECK(err_with < 1e-3);
      CHECK(with.encoder_lost == 0);
      // Without: the first closing misses (the jaws back out, and the part may be tried again).
      REQUIRE_FALSE(without.grasps.empty());
      CHECK_FALSE(without.grasps[0].held);
    }
}

TEST_CASE("planner: an encoder that jumps, falls silent or sends a zero scale mid-track is refused and said, and the part "
          "is gripped on vision alone",
          "[nodes]") {
  for (const auto fault : {Script::EncoderFault::Jump, Script::EncoderFault::Silent, Script::EncoderFault::Malformed}) {
    Script sc;
    sc.encoder = true;
    sc.encoder_fault = fault;
    sc.encoder_fault_s = 0.9;  // in TRACK, with the encoder in use
    const Run r = run_cell(sc);
    INFO("fault " << static_cast<int>(fault) << ": " << names(r.states));
    CHECK(names(r.states) == names(kCycle));
    REQUIRE(r.grasps.size() == 1);
    CHECK(r.held);
    CHECK(r.encoder_lost >= 1);
    if (fault == Script::EncoderFault::Jump) CHECK(r.encoder_jumps >= 1);
    if (fault == Script::EncoderFault::Malformed) CHECK(r.rejected >= 1);
  }
}

TEST_CASE("planner: (15b) a feature the newest measurement missed is carried on from its own time: the target runs smoothly "
          "with the belt and the jaws close on the part",
          "[nodes]") {
  for (const bool encoder : {false, true}) {
    Script sc;
    sc.belt_mps = 0.5;
    sc.point0_every_other = true;
    sc.encoder = encoder;
    const Run r = run_cell(sc, nodes::GripMethod::Relative15b);
    INFO((encoder ? "with" : "without") << " the encoder: " << names(r.states));
    CHECK(names(r.states) == names(kCycle));
    REQUIRE(r.grasps.size() == 1);
    CHECK(r.held);
    CHECK((r.grasps[0].X_RG_target.translation() - r.X_RGa_true_at_close.translation()).norm() < 1e-3);
    // Settled TRACK (its last 0.3 s, the turn taken up): each target is the last one moved on by the belt.
    // Carried from the newest measurement's time instead, feature 0 would lag by a frame (17 mm) every
    // second frame and pull the relative orientation's Gb to and fro by millimetres.
    const std::int64_t grip_utime = r.state_utimes[4];
    double worst = 0;
    int n = 0;
    for (std::size_t k = 1; k < r.track.size(); ++k) {
      if (r.track[k].first >= grip_utime || r.track[k - 1].first < grip_utime - 300000) continue;
      const Vec3 p0 = msgs::from_lcm(r.track[k - 1].second.X_RG, "X_RG").translation();
      const Vec3 p1 = msgs::from_lcm(r.track[k].second.X_RG, "X_RG").translation();
      const double dt = static_cast<double>(r.track[k].first - r.track[k - 1].first) / 1e6;
      worst = std::max(worst, (p1 - p0 - Vec3(0, sc.belt_mps * dt, 0)).norm());
      ++n;
    }
    INFO(n << " settled TRACK targets, worst step off the belt's " << worst * 1e3 << " mm");
    CHECK(n > 50);
    CHECK(worst < 0.2e-3);
  }
}

TEST_CASE("planner: (15b) a part whose pose comes before three features in both views is followed on its pose at once, "
          "and gripped on (15b) once they come",
          "[nodes]") {
  Script sc;
  sc.belt_mps = 0.3;
  sc.two_features_until_s = 0.9;  // 0.6 s after the part appears; TRACK lasts at least 0.8 s
  const Run r = run_cell(sc, nodes::GripMethod::Relative15b);
  INFO(names(r.states));
  CHECK(names(r.states) == names(kCycle));
  REQUIRE(r.grasps.size() == 1);
  CHECK(r.held);
  CHECK((r.grasps[0].X_RG_target.translation() - r.X_RGa_true_at_close.translation()).norm() < 1e-3);
  const double t_track = static_cast<double>(r.state_utimes[3] - 1000000) / 1e6;
  const double t_grip = static_cast<double>(r.state_utimes[4] - 1000000) / 1e6;
  INFO("TRACK at " << t_track << " s, GRIP at " << t_grip << " s");
  CHECK(t_track < 0.45);  // two measurements after the part appears at 0.3 s, not after the features at 0.9 s
  CHECK(t_grip >= 0.9);   // settled on (15b) only
  // Followed on its pose meanwhile: the commands of the first half second move with the belt.
  int moving = 0;
  for (const auto& [utime, c] : r.track)
    if (utime < r.state_utimes[3] + 500000) moving += std::abs(c.target_twist[1] - sc.belt_mps) < 0.01;
  CHECK(moving > 50);
}

TEST_CASE("planner: a large turn about the part's axis goes on into the blind approach, and the jaws close only once it is "
          "taken up",
          "[nodes]") {
  // A part turned 1.4 rad on the belt: 0.93 s of turning at 1.5 rad/s, longer than TRACK's 0.8 s.
  Script sc;
  sc.part_yaw_rad = 1.4;
  const Run early = run_cell(sc);
  sc.turn_in_grip_fraction = 0;
  const Run first = run_cell(sc);
  for (const Run* r : {&early, &first}) {
    INFO(names(r->states));
    CHECK(names(r->states) == names(kCycle));
    REQUIRE(r->grasps.size() == 1);
    CHECK(r->held);
    const Vec3 x_G = r->grasps[0].X_RG_target.linear().col(0);
    CHECK(std::abs(std::atan2(x_G.y(), x_G.x())) == Approx(1.4).margin(0.01));
  }
  const double track_early = static_cast<double>(early.state_utimes[4] - early.state_utimes[3]) / 1e6;
  const double track_first = static_cast<double>(first.state_utimes[4] - first.state_utimes[3]) / 1e6;
  INFO("TRACK " << track_early << " s with the turn's end in the approach, " << track_first << " s turning first");
  CHECK(track_early < 0.85);
  CHECK(track_first > 0.93);
  // The first GRIP command still turns (the rest of the turn, at the same rate).
  for (const auto& [utime, c] : early.track)
    if (utime >= early.state_utimes[4]) {
      CHECK(Vec3(c.target_twist[3], c.target_twist[4], c.target_twist[5]).norm() == Approx(1.5).epsilon(0.02));
      break;
    }
}

TEST_CASE("planner: the turn fed forward in the twist is the turn commanded from sample to sample, at any status rate",
          "[nodes]") {
  for (const double hz : {100.0, 250.0, 500.0}) {
    Script sc;
    sc.status_hz = hz;
    const Run r = run_cell(sc);
    INFO(hz << " Hz");
    int turning = 0;
    for (std::size_t k = 0; k + 1 < r.track.size(); ++k) {
      const arm_command_t &a = r.track[k].second, &b = r.track[k + 1].second;
      const double w = Vec3(a.target_twist[3], a.target_twist[4], a.target_twist[5]).norm();
      const double w_next = Vec3(b.target_twist[3], b.target_twist[4], b.target_twist[5]).norm();
      if (w < 1.0 || w_next < 1.0) continue;  // the turn is taken up at 1.5 rad/s; the belt does not turn the part
      const double dt = static_cast<double>(r.track[k + 1].first - r.track[k].first) / 1e6;
      const Mat3 Ra = msgs::from_lcm(a.X_RG, "X_RG").linear(), Rb = msgs::from_lcm(b.X_RG, "X_RG").linear();
      CHECK(rotation_distance(Ra, Rb) / dt == Approx(w).epsilon(0.02));
      ++turning;
    }
    // 0.3 rad at 1.5 rad/s: 0.2 s of turning samples.
    CHECK(turning >= static_cast<int>(0.15 * hz));
  }
}

TEST_CASE("planner: the approach fed forward in the twist, extrapolated as long as the arm does without news, stops at Ga",
          "[nodes]") {
  // A planner killed in the blind approach leaves the arm extrapolating its last target along its twist
  // until the watchdog: that must not carry the jaws below Ga (into the belt). Ga is 25 cm straight below
  // Gb in this cell, at z = 0.5 m, and the belt is level.
  for (const double hz : {100.0, 250.0}) {
    Script sc;
    sc.status_hz = hz;
    const Run r = run_cell(sc);
    INFO(hz << " Hz: " << names(r.states));
    REQUIRE(names({r.states.begin(), r.states.begin() + 6}) == names({kCycle.begin(), kCycle.begin() + 6}));
    const std::int64_t from = r.state_utimes[4], to = r.state_utimes[5];
    const double z_Ga = Cell().taught.X_RGa.translation().z();
    double lowest = 1e9;
    int n = 0, descending = 0;
    for (const auto& [utime, c] : r.track) {
      if (utime < from || utime >= to) continue;
      ++n;
      const double z = msgs::from_lcm(c.X_RG, "X_RG").translation().z(), vz = c.target_twist[2];
      lowest = std::min(lowest, z + vz * kTrackExtrapolationS);
      descending += vz < -0.05;
    }
    INFO(n << " approach commands, " << descending << " feeding the descent forward faster than 5 cm/s");
    CHECK(lowest >= z_Ga - 1e-9);
    CHECK(descending > n / 2);  // the approach is still fed forward, only not past its end
  }
}

TEST_CASE("planner: features gone in TRACK stop and hold the arm, and two fresh ones resume the track", "[nodes]") {
  Script sc;
  sc.gap_start_s = 0.7;  // in TRACK (it lasts at least 0.8 s)
  sc.gap_s = 0.4;
  const Run r = run_cell(sc);
  INFO(names(r.states));
  const std::vector<State> expected = {State::LookStart, State::LookMoving, State::Search, State::Track,
                                       State::Hold,      State::Track,      State::Grip};
  REQUIRE(r.states.size() >= expected.size());
  CHECK(names({r.states.begin(), r.states.begin() + static_cast<long>(expected.size())}) == names(expected));
  CHECK(r.holds == 1);
  // The hold sent a STOP, and nothing but TRACK commands after it until the grip.
  bool stop = false;
  for (const arm_command_t& c : r.one_shots) stop = stop || c.mode == arm_command_t::MODE_STOP;
  CHECK(stop);
  REQUIRE(r.grasps.size() == 1);
  CHECK(r.grasps[0].held);
}

TEST_CASE("planner: identical parts side by side: it keeps to the tracker's instance it took, also under a new name after a gap, "
          "and grips that part, both loop equations",
          "[nodes]") {
  for (const auto method : {nodes::GripMethod::Exterior15a, nodes::GripMethod::Relative15b}) {
    for (const bool gap : {false, true}) {
      Script sc;
      sc.own_track_id = 2;
      sc.neighbour_behind_m = 0.15;  // an identical part upstream, named first in every pair once it is in view
      sc.neighbour_from_s = 0.5;
      if (gap) sc.gap_start_s = 0.7, sc.gap_s = 0.4, sc.own_track_after_gap = 5;
      const Run r = run_cell(sc, method);
      INFO("(" << nodes::to_string(method) << ") gap " << gap << ": " << names(r.states));
      REQUIRE(r.grasps.size() == 1);
      CHECK(r.grasps[0].held);
      // The jaws closed on its own part, where it really was.
      CHECK((r.grasps[0].X_RG_target.translation() - r.X_RGa_true_at_close.translation()).norm() < 2e-3);
      CHECK(r.holds == (gap ? 1 : 0));
      // Not one TRACK target up to the grasp pulled towards the neighbour, 15 cm away: no step over 1 cm (the belt
      // moves 0.4 mm a sample), or over the 4 cm the part travelled while the arm was held.
      double worst_jump = 0;
      for (std::size_t i = 1; i < r.track.size() && r.track[i].second.utime < r.grasps[0].utime; ++i)
        worst_jump = std::max(worst_jump, (msgs::from_lcm(r.track[i].second.X_RG, "").translation() -
                                           msgs::from_lcm(r.track[i - 1].second.X_RG, "").translation()).norm());
      CHECK(worst_jump < (gap ? 0.045 : 0.01));
    }
  }
  // The own part gone after the gap, the neighbour 0.15 m upstream still in view: held, then given up and
  // back to Look; never followed onto the neighbour.
  Script sc;
  sc.own_track_id = 2;
  sc.neighbour_behind_m = 0.15;
  sc.neighbour_from_s = 0.5;
  sc.gap_start_s = 0.7, sc.gap_s = 10;
  const Run r = run_cell(sc);
  INFO(names(r.states));
  const std::vector<State> expected = {State::LookStart, State::LookMoving, State::Search, State::Track, State::Hold, State::LookStart};
  REQUIRE(r.states.size() >= expected.size());
  CHECK(names({r.states.begin(), r.states.begin() + static_cast<long>(expected.size())}) == names(expected));
}

TEST_CASE("planner: identical parts: one first seen already past the taught part, leaving the view, is let pass and the "
          "next one taken, and alone nothing is sent for it",
          "[nodes]") {
  // The part 4 cm past the taught one and moving away at 0.1 m/s (acquire_past_m 3 cm); an identical part
  // 0.15 m upstream comes into view 0.2 s later.
  Script sc;
  sc.start_y_m = 0.04;
  sc.own_track_id = 2;
  sc.neighbour_behind_m = 0.15;
  sc.neighbour_from_s = 0.5;
  sc.duration_s = 2;
  const Run r = run_cell(sc);
  INFO(names(r.states));
  CHECK(r.first_track_id == 1);
  REQUIRE(!r.track.empty());
  // The first TRACK target is over the part upstream (at y -0.11 + 0.1 t), not 0.15 m downstream of it.
  const double t_first = static_cast<double>(r.track.front().first - 1000000) / 1e6;
  const double y_neighbour = sc.start_y_m - sc.neighbour_behind_m + sc.belt_mps * (t_first - sc.appear_s);
  CHECK(std::abs(msgs::from_lcm(r.track.front().second.X_RG, "").translation().y() - y_neighbour) < 0.02);
  // Alone, it passes: the planner stays in SEARCH and sends no TRACK.
  sc.neighbour_behind_m = 0;
  const Run alone = run_cell(sc);
  INFO(names(alone.states));
  CHECK(alone.states.back() == State::Search);
  CHECK(alone.track.empty());
  // 1 cm past (within acquire_past_m) it is taken.
  sc.start_y_m = 0.01;
  const Run taken = run_cell(sc);
  CHECK(taken.first_track_id == 2);
}

TEST_CASE("planner: a lift the arm does not carry out is stopped after lift_timeout_s, and the part is placed from there",
          "[nodes]") {
  Script sc;
  sc.lift_refused = true;
  sc.duration_s = 9;
  const Run r = run_cell(sc);
  INFO(names(r.states));
  const auto lift = std::find(r.states.begin(), r.states.end(), State::Lift);
  REQUIRE(lift != r.states.end());
  REQUIRE(std::next(lift) != r.states.end());
  CHECK(*std::next(lift) == State::LiftStopping);
  const std::size_t k = static_cast<std::size_t>(lift - r.states.begin());
  CHECK((r.state_utimes[k + 1] - r.state_utimes[k]) * 1e-6 == Approx(2.0).margin(0.02));
  CHECK(std::find(r.states.begin(), r.states.end(), State::ToPlace) != r.states.end());
  CHECK(r.refused == 1);
}

TEST_CASE("planner: jaws shut on nothing: the gripper backs out along the approach opening them, then goes back to Look",
          "[nodes]") {
  Script sc;
  sc.jaws_miss = true;
  const Run r = run_cell(sc);
  INFO(names(r.states));
  const std::vector<State> expected = {State::LookStart, State::LookMoving, State::Search,    State::Track,
                                       State::Grip,      State::Closing,    State::Retreat,   State::LookStart,
                                       State::LookStopping, State::LookMoving, State::Search};
  REQUIRE(r.states.size() >= expected.size());
  CHECK(names({r.states.begin(), r.states.begin() + static_cast<long>(expected.size())}) == names(expected));
  REQUIRE(r.grasps.size() >= 1);
  CHECK_FALSE(r.grasps[0].held);
  CHECK(r.holds == 0);
  // No STOP with the jaws shut around the part: TRACK commands from the close until the retreat ends,
  // OPEN among them, their target climbing to Gb's height above the close (Gb is 25 cm straight above
  // Ga in this cell).
  const std::size_t i = 6;
  const std::int64_t from = r.state_utimes[i], to = r.state_utimes[i + 1];
  const double z_close = r.grasps[0].X_RG_target.translation().z();
  bool opened = false;
  double z_top = z_close;
  int n = 0;
  for (const auto& [utime, c] : r.track) {
    if (utime < from || utime > to) continue;
    ++n;
    opened = opened || c.gripper == arm_command_t::GRIPPER_OPEN;
    z_top = std::max(z_top, msgs::from_lcm(c.X_RG, "X_RG").translation().z());
  }
  CHECK(n >= 2);
  CHECK(opened);
  CHECK(z_top - z_close == Approx(0.25).margin(1e-3));
  const Cell cell;
  CHECK(cell.taught.X_RGb.translation().z() - cell.taught.X_RGa.translation().z() == Approx(0.25).margin(1e-9));
  for (const arm_command_t& c : r.one_shots) CHECK_FALSE((c.utime >= from && c.utime < to));
}

TEST_CASE("planner: started with the jaws in the work zone, it backs out to Gb's plane along the approach before the PTP to Look",
          "[nodes]") {
  Script sc;
  sc.start_at_ga = true;
  sc.appear_s = 2.0;  // no part in this run
  sc.duration_s = 1.9;
  const Run r = run_cell(sc);
  INFO(names(r.states));
  const std::vector<State> expected = {State::LookStart, State::Retreat, State::LookStart, State::LookStopping,
                                       State::LookMoving, State::Search};
  REQUIRE(r.states.size() >= expected.size());
  CHECK(names({r.states.begin(), r.states.begin() + static_cast<long>(expected.size())}) == names(expected));
  // Straight up from Ga to Gb's height (25 cm in this cell), by TRACK commands, before the first PTP.
  REQUIRE_FALSE(r.track.empty());
  const Cell cell;
  const Transform last = msgs::from_lcm(r.track.back().second.X_RG, "X_RG");
  CHECK((last.translation() - (cell.taught.X_RGa.translation() + Vec3(0, 0, 0.25))).norm() < 1e-6);
  const std::int64_t ptp_from = r.state_utimes[3];
  for (const auto& [utime, c] : r.track) CHECK(utime < ptp_from);
  CHECK(r.grasps.empty());
  // An approach that slants (Gb 10 cm along y from above Ga), and the gripper turned 1.6 rad at Ga, as it
  // is for a part turned on the belt: back along the approach it came in on (the taught one turned with
  // it), never along the taught one, to the plane through the taught Gb across it; one retreat.
  sc.gb_shift_y_m = 0.1;
  sc.start_turn_rad = 1.6;
  const Run turned = run_cell(sc);
  INFO(names(turned.states));
  CHECK(names({turned.states.begin(), turned.states.begin() + static_cast<long>(expected.size())}) == names(expected));
  REQUIRE_FALSE(turned.track.empty());
  const Vec3 p_Ga = cell.taught.X_RGa.translation(), Ga_to_Gb(0, 0.1, 0.25);
  const Vec3 d = (rotation_exp(Vec3(0, 0, 1.6)) * Ga_to_Gb).normalized();
  const Vec3 end = msgs::from_lcm(turned.track.back().second.X_RG, "X_RG").translation();
  CHECK((end - (p_Ga + Ga_to_Gb.dot(d) * d)).norm() < 1e-6);
  CHECK(end.z() - p_Ga.z() > 0.2);  // the fingers well above the part
  // Every target on that line: the fingers leave the part the way they came.
  for (const auto& [utime, c] : turned.track) {
    const Vec3 p = msgs::from_lcm(c.X_RG, "X_RG").translation() - p_Ga;
    CHECK((p - p.dot(d) * d).norm() < 1e-6);
  }
}

TEST_CASE("planner: backing out that does not get there stops after retreat_timeout_s and goes to Look by PTP", "[nodes]") {
  Script sc;
  sc.start_at_ga = true;
  sc.track_refused = true;
  sc.appear_s = 5.0;  // no part in this run
  sc.duration_s = 4.5;
  const Run r = run_cell(sc);
  INFO(names(r.states));
  const std::vector<State> expected = {State::LookStart, State::Retreat, State::LookStopping, State::LookMoving, State::Search};
  REQUIRE(r.states.size() >= expected.size());
  CHECK(names({r.states.begin(), r.states.begin() + static_cast<long>(expected.size())}) == names(expected));
  CHECK(static_cast<double>(r.state_utimes[2] - r.state_utimes[1]) * 1e-6 == Approx(3.0).margin(0.01));
  CHECK(r.refused == 1);
}

TEST_CASE("planner: a part too fast for the TRACK limits is given up before anything is sent for it", "[nodes]") {
  Script sc;
  sc.belt_mps = 2.0;  // beyond 90 % of the 1.5 m/s TRACK limit
  sc.duration_s = 1.5;
  const Run r = run_cell(sc);
  INFO(names(r.states));
  CHECK(r.refused >= 1);
  CHECK(r.track.empty());
  CHECK(r.grasps.empty());
  for (State s : r.states) CHECK(s != State::Grip);
}

namespace {
// Opens and decodes the cell_t a planner publishes (through LCM's C subscription: lcm-cpp 1.3's untyped
// member-function one trips UBSan's vptr check).
struct CellSink {
  const msgs::BusAuth* auth;
  std::vector<msgs::CellDescription>* got;
  int* refused;
  static void on(const lcm_recv_buf_t* rb, const char* ch, void* self) {
    const auto* s = static_cast<CellSink*>(self);
    int n = 0;
    std::string why;
    cell_t m;
    if (s->auth->open(ch, rb->data, static_cast<int>(rb->data_size), &n, &why) != msgs::Reject::None ||
        msgs::decode(rb->data, n, m, {}, &why) != msgs::Reject::None) {
      ++*s->refused;
      return;
    }
    s->got->push_back(msgs::from_lcm(m));
  }
};
}  // namespace

TEST_CASE("planner: its grip status carries the predicted path of the next second, where the belt takes the part, with and "
          "without the encoder",
          "[nodes]") {
  for (const bool encoder : {false, true}) {
    Script sc;
    sc.encoder = encoder;
    sc.belt_mps = 0.25;
    sc.part_yaw_rad = 0;
    const Run r = run_cell(sc);
    REQUIRE(r.last_track_status);
    const grip_status_t& g = *r.last_track_status;
    REQUIRE(g.num_path == 10);
    CHECK(g.path_dt_s == 0.1);
    // The part: at (1.2, -0.05, 0.5) until appear_s, then along y at the belt's speed.
    const double t = static_cast<double>(g.utime - 1000000) / 1e6;
    double worst = 0;
    for (int k = 0; k < g.num_path; ++k) {
      const Vec3 truth(1.2, -0.05 + sc.belt_mps * (t + (k + 1) * g.path_dt_s - sc.appear_s), 0.5);
      worst = std::max(worst, (Vec3(g.path_p_R[k][0], g.path_p_R[k][1], g.path_p_R[k][2]) - truth).norm());
    }
    INFO("encoder " << encoder << ": the path a second ahead is off by at most " << worst * 1e3 << " mm");
    CHECK(worst < 1e-3);
    CHECK(r.paths_outside_following == 0);
  }
}

TEST_CASE("planner: publishes the cell's description once a second, with its own arm, tool and the taught grip on the part",
          "[nodes]") {
  const Cell cell;
  lcm::LCM lcm("memq://");
  nodes::PlannerNodeConfig pc = cell.config(nodes::GripMethod::Exterior15a);
  pc.auth = msgs::BusAuth({msgs::CellKey::random()});
  msgs::CellDescription d;
  PinholeCamera cam;
  cam.width = 640, cam.height = 480, cam.intr = {600, 601, 0, 320, 240};
  d.cameras = {{cam, cell.taught.X_FC1}};
  d.part_size = Vec3(0.3, 0.2, 0.1);
  d.belt = msgs::CellBelt{Vec3(1.2, 0, 0.45), Vec3::UnitY(), 3, 0.5};
  d.arm.d1 = 99;  // the planner's own geometry wins
  pc.cell = d;
  nodes::PlannerNode planner(lcm, pc);
  std::vector<msgs::CellDescription> got;
  int refused = 0;
  CellSink sink{&pc.auth, &got, &refused};
  lcm_subscribe(lcm.getUnderlyingLCM(), pc.channels.cell().c_str(), &CellSink::on, &sink);
  for (int k = 0; k < 625; ++k) {  // 2.5 s at 250 Hz
    arm_status_t s{};
    s.utime = 1000000 + k * 4000;
    s.seq = k;
    for (int i = 0; i < 6; ++i) s.q[i] = cell.taught.q_look[i];
    msgs::to_lcm(cell.taught.X_RF_look, s.X_RF);
    s.gripper_opening_m = 0.1;
    s.mode = arm_command_t::MODE_HOLD;
    s.command_seq = -1;
    msgs::publish(lcm, pc.auth, pc.channels.arm_status(), s);
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  CHECK(refused == 0);
  REQUIRE(got.size() == 3);  // at 0, 1 and 2 s
  const msgs::CellDescription& c = got.back();
  CHECK(c.arm.d1 == pc.geometry.d1);
  CHECK(c.cameras.size() == 1);
  CHECK(c.cameras[0].cam.intr.fy == 601);
  CHECK(c.part_size == d.part_size);
  REQUIRE(c.belt);
  CHECK(c.belt->width == 0.5);
  CHECK(c.X_FG.matrix() == cell.taught.X_FG.matrix());
  REQUIRE(c.X_WGb);
  REQUIRE(c.X_WGa);
  // The taught poses, back in R through the part at Look.
  CHECK((cell.X_RW_look * *c.X_WGb).matrix().isApprox(cell.taught.X_RGb.matrix(), 1e-9));
  CHECK((cell.X_RW_look * *c.X_WGa).matrix().isApprox(cell.taught.X_RGa.matrix(), 1e-9));
  pc.cell.reset();
  lcm::LCM quiet("memq://");
  nodes::PlannerNode silent(quiet, pc);
  got.clear();
  lcm_subscribe(quiet.getUnderlyingLCM(), pc.channels.cell().c_str(), &CellSink::on, &sink);
  arm_status_t s{};
  s.utime = 1000000;
  for (int i = 0; i < 6; ++i) s.q[i] = cell.taught.q_look[i];
  msgs::to_lcm(cell.taught.X_RF_look, s.X_RF);
  s.command_seq = -1;
  msgs::publish(quiet, pc.auth, pc.channels.arm_status(), s);
  while (quiet.handleTimeout(0) > 0) {
  }
  CHECK(got.empty());
}

TEST_CASE("planner: parts lying flat on the belt: vision's height and tilt are dropped, the grip keeps the taught height, "
          "and a part tipped over is refused",
          "[nodes]") {
  for (const auto method : {nodes::GripMethod::Exterior15a, nodes::GripMethod::Relative15b}) {
    Script sc;
    sc.bias_lift_m = 0.002;
    sc.bias_tilt_rad = 0.02;  // 1.1 deg, inside off_plane_rad
    const Run free = run_cell(sc, method);
    sc.rest_plane = true;
    const Run flat = run_cell(sc, method);
    INFO("(" << nodes::to_string(method) << "): " << names(flat.states));
    REQUIRE(free.grasps.size() == 1);
    REQUIRE(flat.grasps.size() == 1);
    CHECK(flat.held);
    const auto dz = [](const Run& r) { return r.grasps[0].X_RG_target.translation().z() - r.X_RGa_true_at_close.translation().z(); };
    // The tool's approach axis against the taught grip's (the part turns on the belt about the same axis).
    const Vec3 z_taught = Cell().taught.X_RGa.linear().col(2);
    const auto tilt = [&](const Run& r) {
      return std::acos(std::clamp(r.grasps[0].X_RG_target.linear().col(2).dot(z_taught), -1.0, 1.0));
    };
    INFO("free: dz " << dz(free) * 1e3 << " mm, tilt " << tilt(free) << " rad; flat: dz " << dz(flat) * 1e3 << " mm, tilt " << tilt(flat));
    // Free: the target carries vision's error; flat: none of it.
    CHECK(dz(free) == Approx(0.002).margin(2e-4));
    CHECK(tilt(free) == Approx(0.02).margin(2e-3));
    CHECK(std::abs(dz(flat)) < 1e-6);
    CHECK(tilt(flat) < 1e-6);
    CHECK(flat.off_plane == 0);
    // The same error at teaching too, and the part turned nearly half a turn on the belt, so that the jaws
    // grip its symmetric twin: the turn is about the belt's normal, not about the part's axis as vision
    // saw it at teaching (which would tilt the grip by twice vision's tilt).
    sc.teach_biased = true;
    sc.part_yaw_rad = 3.0;
    const Run twin = run_cell(sc, method);
    REQUIRE(twin.grasps.size() == 1);
    CHECK(twin.held);
    CHECK(std::abs(twin.grasps[0].turn_rad) == Approx(M_PI));
    CHECK(tilt(twin) < 1e-6);
    CHECK(std::abs(dz(twin)) < 1e-6);
    // Tipped over (0.1 rad): every measurement refused and said; the planner never goes for it.
    sc.bias_tilt_rad = 0.1;
    const Run tipped = run_cell(sc, method);
    CHECK(tipped.grasps.empty());
    CHECK(tipped.off_plane > 100);
    CHECK(names(tipped.states) == "LookStart LookMoving Search");
  }
}

TEST_CASE("planner: with the encoder, a part's own motion on the belt is carried on only briefly past the last "
          "measurement: through the blind approach the part rides with the belt as last seen",
          "[nodes]") {
  Script sc;
  sc.encoder = true;
  sc.slip_mps = 0.002;  // a part creeping 2 mm/s along the belt
  const Run rides = run_cell(sc);
  sc.max_residual_extrapolation_s = 10;
  const Run carried = run_cell(sc);
  REQUIRE(rides.grasps.size() == 1);
  REQUIRE(carried.grasps.size() == 1);
  const auto dy = [](const Run& r) { return r.grasps[0].X_RG_target.translation().y() - r.X_RGa_true_at_close.translation().y(); };
  const double blind = rides.grasps[0].blind_s;
  INFO("blind " << blind << " s: rides " << dy(rides) * 1e3 << " mm, carried " << dy(carried) * 1e3 << " mm");
  CHECK(rides.encoder_lost == 0);
  // Riding with the belt the jaws fall behind by the creep over the blind approach, less the 0.1 s carried.
  CHECK(dy(rides) == Approx(-0.002 * (blind - 0.1)).margin(2e-4));
  // Carried on, the creep is followed to the grasp.
  CHECK(std::abs(dy(carried)) < 2e-4);
}

TEST_CASE("planner: a TRACK target is for the instant its command is stamped with, also when a message newer than the "
          "arm status it answers came first",
          "[nodes]") {
  // The encoder's samples stamped 3 ms after the arm status that follows each (two processes' clocks over
  // RSI: the simulator's samples and the arm node's statuses): the commands then go out stamped 3 ms later,
  // and their targets must be 3 ms further on (0.3 mm at 0.1 m/s), or the arm, taking each as of its
  // stamp, follows 3 ms behind.
  Script sc;
  sc.encoder = true;
  const auto offsets = [&](std::int64_t lead_us) {
    sc.encoder_lead_us = lead_us;
    const Run r = run_cell(sc);
    // TRACK commands in TRACK: the target's y against the part's true y at the command's own stamp.
    std::int64_t grip_utime = 0;
    for (std::size_t i = 0; i < r.states.size(); ++i)
      if (r.states[i] == State::Grip) grip_utime = r.state_utimes[i];
    REQUIRE(grip_utime > 0);
    std::vector<double> e;
    for (const auto& [status_utime, c] : r.track) {
      if (status_utime < grip_utime - 300000 || status_utime >= grip_utime) continue;
      CHECK(c.utime - status_utime == lead_us);
      const double t = static_cast<double>(c.utime - 1000000) / 1e6;
      e.push_back(msgs::from_lcm(c.X_RG, "").translation().y() - (sc.start_y_m + sc.belt_mps * (t - sc.appear_s)));
    }
    REQUIRE(e.size() > 50);
    return e;
  };
  const std::vector<double> same = offsets(0), later = offsets(3000);
  REQUIRE(same.size() == later.size());
  double worst = 0;
  for (std::size_t i = 0; i < same.size(); ++i) worst = std::max(worst, std::abs(later[i] - same[i]));
  // The target's offset from the part (the taught Gb over it) is the same either way.
  CHECK(worst < 2e-5);
}
