#include "vgrip/nodes/planner_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"
#include "planner_time.hpp"

namespace vgrip::nodes {

using namespace planner_time;

namespace {

constexpr double kAlignedRad = 1e-9;  // the turn counts as taken up (phi_ is set to its goal exactly)
}  // namespace

const char* to_string(GripMethod m) { return m == GripMethod::Exterior15a ? "15a" : "15b"; }

GripMethod grip_method_from_string(const std::string& s) {
  if (s == "15a") return GripMethod::Exterior15a;
  if (s == "15b") return GripMethod::Relative15b;
  throw std::invalid_argument("grip method '" + s + "': 15a (exterior orientation) or 15b (relative orientation)");
}

const char* to_string(PlannerNode::Phase p) {
  switch (p) {
    case PlannerNode::Phase::Search: return "SEARCH";
    case PlannerNode::Phase::Track: return "TRACK";
    case PlannerNode::Phase::Grip: return "GRIP";
    case PlannerNode::Phase::Lift: return "LIFT";
    case PlannerNode::Phase::Place: return "PLACE";
    case PlannerNode::Phase::Hold: return "HOLD";
  }
  return "?";
}

const char* to_string(PlannerNode::State s) {
  using S = PlannerNode::State;
  switch (s) {
    case S::LookStart: return "LookStart";
    case S::LookStopping: return "LookStopping";
    case S::LookMoving: return "LookMoving";
    case S::Search: return "Search";
    case S::Track: return "Track";
    case S::Grip: return "Grip";
    case S::Closing: return "Closing";
    case S::Retreat: return "Retreat";
    case S::Lift: return "Lift";
    case S::LiftStopping: return "LiftStopping";
    case S::ToPlace: return "ToPlace";
    case S::Release: return "Release";
    case S::Hold: return "Hold";
  }
  return "?";
}

PlannerNode::Phase PlannerNode::phase_of(State s) {
  switch (s) {
    case State::LookStart:
    case State::LookStopping:
    case State::LookMoving:
    case State::Search: return Phase::Search;
    case State::Track: return Phase::Track;
    case State::Grip:
    case State::Closing: return Phase::Grip;
    case State::Retreat:
    case State::Lift:
    case State::LiftStopping: return Phase::Lift;
    case State::ToPlace:
    case State::Release: return Phase::Place;
    case State::Hold: return Phase::Hold;
  }
  return Phase::Hold;
}

PlannerNode::PlannerNode(lcm::LCM& lcm, const PlannerNodeConfig& cfg)
    : lcm_(lcm),
      cfg_(cfg),
      grip_(cfg.taught.grip()),
      X_WGb_(cfg.taught.X_WGb()),
      turn_axis_W_(cfg.rest_normal_R ? Vec3(cfg.taught.X_RW_look().linear().transpose() * *cfg.rest_normal_R) : Vec3::UnitZ()),
      arm_(cfg.geometry, cfg.limits),
      pose_(cfg.pose_filter),
      belt_(cfg.belt),
      pose_on_belt_(cfg.pose_filter) {
  cfg.envelope.validate();
  if (cfg.method == GripMethod::Relative15b && cfg.taught.p_C1.size() < 3)
    throw std::invalid_argument("planner: (15b) needs at least 3 taught points, the taught cell has " +
                                std::to_string(cfg.taught.p_C1.size()));
  if (cfg.taught.point_ids.size() != cfg.taught.p_C1.size())
    throw std::invalid_argument("planner: taught point ids and points differ in number");
  for (int id : cfg.taught.point_ids) points_.emplace(id, PointFilter(cfg.point_filter));
  if (cfg.cell) {
    cell_ = cfg.cell;
    cell_->arm = cfg.geometry;
    cell_->X_FG = cfg.taught.X_FG;
    cell_->X_WGb = X_WGb_;
    cell_->X_WGa = cfg.taught.X_WGa();
    cell_->symmetry = cfg.taught.symmetry;
  }
  // A tracker or arm driver that restarts is taken back once its stream has been older for a while.
  features_in_ = std::make_unique<runtime::Inbox<features_t>>(lcm, cfg.auth, cfg.channels.features(), health_, clock_,
                                                     [this](const features_t& m) { on_features(m); }, cfg.inbox);
  status_in_ = std::make_unique<runtime::Inbox<arm_status_t>>(lcm, cfg.auth, cfg.channels.arm_status(), health_, clock_,
                                                     [this](const arm_status_t& m) { on_status(m); }, cfg.inbox);
  if (cfg.use_encoder)
    conveyor_in_ = std::make_unique<runtime::Inbox<conveyor_t>>(lcm, cfg.auth, cfg.channels.conveyor(), health_, clock_,
                                                       [this](const conveyor_t& m) { on_conveyor(m); }, cfg.inbox);
}

PlannerNode::~PlannerNode() = default;

void PlannerNode::send(ArmCommand c, std::int8_t gripper) {
  // The last check before the wire: nothing outside the envelope leaves the planner (a stop goes instead).
  if (const std::string e = cfg_.envelope.violation(c, arm_, cfg_.taught.X_FG); !e.empty()) {
    ++refused_;
    message_ = std::string(to_string(c.mode)) + " not sent, outside the envelope: " + e + "; arm stopped";
    c = ArmCommand{};
    c.mode = ArmMode::Stop;
    gripper = arm_command_t::GRIPPER_KEEP;
  }
  arm_command_t m = msgs::to_lcm(c, clock_.now(), cmd_seq_++);
  m.gripper = gripper;
  m.features_seq = meas_seq_;
  m.features_utime = have_meas_ ? meas_utime_ : 0;
  m.horizon_s = last_horizon_;
  msgs::publish(lcm_, cfg_.auth, cfg_.channels.arm_command(), m);
  if (c.mode != ArmMode::Track) sent_seq_ = m.seq;
  // A one-shot command (PTP, STOP, HOLD) is sent again until the arm reports it; a streamed TRACK
  // command is followed by the next one anyway, and supersedes any one-shot before it.
  unacked_.reset();
  if (c.mode != ArmMode::Track) unacked_ = std::make_unique<arm_command_t>(m), unacked_sent_utime_ = m.utime;
}

void PlannerNode::send_stop(std::int8_t gripper) {
  ArmCommand stop;
  stop.mode = ArmMode::Stop;
  send(stop, gripper);
}

void PlannerNode::send_ptp(const Joints& q) {
  ArmCommand ptp;
  ptp.mode = ArmMode::Ptp;
  ptp.joint_target = true;
  ptp.q = q;
  ptp.speed_fraction = cfg_.ptp_speed_fraction;
  send(ptp);
}

void PlannerNode::watchdog_hold(const std::string& why) {
  send_stop();
  ++watchdog_holds_;
  enter(State::Hold, why);
}

void PlannerNode::resend_unacked(const arm_status_t& m) {
  if (!unacked_) return;
  if (m.command_seq >= unacked_->seq) return unacked_.reset();
  if (since_us(m.utime, unacked_sent_utime_) < cfg_.resend_us) return;
  // The same seq (the arm drops it as a duplicate if the first one did arrive), stamped and signed anew.
  arm_command_t again = *unacked_;
  again.utime = clock_.now();
  msgs::publish(lcm_, cfg_.auth, cfg_.channels.arm_command(), again);
  unacked_sent_utime_ = m.utime;
  ++resent_;
}

bool PlannerNode::at_rest(const arm_status_t& m) const {
  return m.mode == arm_command_t::MODE_HOLD && m.command_seq >= sent_seq_;
}

bool PlannerNode::ptp_done(const arm_status_t& m, const Joints& target) const {
  if (!at_rest(m)) return false;
  Joints q;
  for (int i = 0; i < 6; ++i) q[i] = m.q[i];
  return (q - target).cwiseAbs().maxCoeff() < cfg_.ptp_done_rad;
}

void PlannerNode::enter(State s, const std::string& why) {
  from_ = state_;
  state_ = s;
  if (!why.empty()) message_ = why;
  state_utime_ = clock_.now();
}

void PlannerNode::start_part() {
  // The grip's turn about the part's axis: from where the gripper is now to the taught grip (or the
  // nearest symmetric one), taken up gradually so the cameras stay on the part.
  phi_ = phi_goal_ = 0;
  turn_utime_.reset();
  track_start_utime_ = clock_.now();
  settled_ = 0;
}

void PlannerNode::on_status(const arm_status_t& m) {
  // Command seq from the arm's clock at start: a restarted planner's commands stay newer than its last
  // ones, so the arm, which takes only increasing seq, accepts them (and never a replay); runtime/
  // command_guard.hpp. An arm status older than the last one means the arm side restarted (its stream
  // was re-synchronised): its clock began again, and so do the commands' seq.
  if (cmd_seq_ == 0 || m.utime < last_status_utime_) cmd_seq_ = std::max<std::int64_t>(1, m.utime);
  last_status_utime_ = m.utime;
  update_belt_use(seconds(m.utime));
  resend_unacked(m);
  switch (state_) {
    case State::LookStart: look_start(m); break;
    case State::LookStopping: look_stopping(m); break;
    case State::LookMoving: look_moving(m); break;
    case State::Search: search(m); break;
    case State::Track: track(m); break;
    case State::Grip: grip(m); break;
    case State::Closing: closing(m); break;
    case State::Retreat: retreat(m); break;
    case State::Lift: lift(m); break;
    case State::LiftStopping: lift_stopping(m); break;
    case State::ToPlace: to_place(m); break;
    case State::Release: release(m); break;
    case State::Hold: hold(m); break;
  }
  if (last_health_utime_ == INT64_MIN || since_us(m.utime, last_health_utime_) >= cfg_.health_period_us) {
    msgs::publish(lcm_, cfg_.auth, cfg_.channels.health(), health_.to_lcm(m.utime, health_seq_++));
    if (cell_) msgs::publish(lcm_, cfg_.auth, cfg_.channels.cell(), msgs::to_lcm(*cell_, m.utime, cell_seq_++));
    last_health_utime_ = m.utime;
  }
  if (last_grip_status_utime_ == INT64_MIN || since_us(m.utime, last_grip_status_utime_) >= cfg_.grip_status_period_us) {
    publish_status(m, seconds(m.utime));
    last_grip_status_utime_ = m.utime;
  }
}

// A planner that starts (or restarts) goes to Look from wherever the arm is; one that finds the arm at
// rest takes it as already sent there (if it stands at Look, the search starts as soon as the PTP ends).
void PlannerNode::look_start(const arm_status_t& m) {
  // The approach as the gripper makes it: the taught one turned with the gripper (a grip turns with the
  // part on the belt, and by its symmetric turn). How far past the taught Gb the TCP is along it: beyond
  // Gb's plane lies the work zone, where parts pass (a restart after the arm stopped in the final approach,
  // a part given up in GRIP). Backing out along the taught approach instead, a gripper turned 92 deg
  // dragged its fingers 4 mm into the part it had come for.
  const Vec3 p_Gb = cfg_.taught.X_RGb.translation(), a = (cfg_.taught.X_RGa.translation() - p_Gb).normalized();
  const Transform X_RGp = msgs::from_lcm(m.X_RF, "X_RF") * cfg_.taught.X_FG;
  const Vec3 a_now = X_RGp.linear() * cfg_.taught.X_RGb.linear().transpose() * a;
  const double past_gb = (X_RGp.translation() - p_Gb).dot(a_now);
  if (m.holding_part) {  // (re)started with a part in the jaws: put it down first
    send_stop();
    enter(State::LiftStopping, "a part in the jaws: placing it first");
  } else if (from_ != State::Release && past_gb > cfg_.work_zone_margin_m) {
    lift_target_ = X_RGp;
    lift_target_.translation() -= past_gb * a_now;
    enter(State::Retreat, "the jaws in the work zone: backing out along the approach first");
  } else if (m.mode != arm_command_t::MODE_HOLD) {  // PTP needs the arm at rest
    send_stop();
    enter(State::LookStopping);
  } else {
    send_ptp(cfg_.taught.q_look);
    enter(State::LookMoving);
  }
}

void PlannerNode::look_stopping(const arm_status_t& m) {
  if (!at_rest(m)) return;
  send_ptp(cfg_.taught.q_look);
  enter(State::LookMoving);
}

void PlannerNode::look_moving(const arm_status_t& m) {
  if (ptp_done(m, cfg_.taught.q_look)) {
    forget_part();
    enter(State::Search, "at Look, searching");
  } else if (at_rest(m)) {
    ++refused_;
    enter(State::Hold, "the arm did not reach Look (PTP refused?)");
  }
}

void PlannerNode::search(const arm_status_t& m) {
  // The instance first seen left the view before it was taken up: the next one may be.
  if (!measurement_fresh(m.utime) && track_ != 0) forget_part();
  if (!measurement_fresh(m.utime) || good_in_row_ < cfg_.acquire_samples) return;
  start_part();
  // Initial turn: the taught Gb turned about the part's z to match the current gripper.
  const Transform X_RF = msgs::from_lcm(m.X_RF, "X_RF");
  bool from_pose = false;  // (15b) the part's pose will do until both cameras see its features
  const std::optional<Transform> Gb = before_grip(seconds(m.utime), X_RF, &from_pose);
  if (!Gb) return;
  const Vec3 axis_Gb = X_WGb_.linear().transpose() * turn_axis_W_;
  const Mat3 R_GbGp = Gb->linear().transpose() * (X_RF * cfg_.taught.X_FG).linear();
  phi_ = rotation_log(R_GbGp).dot(axis_Gb);
  const double sector = 2 * M_PI / cfg_.taught.symmetry;
  phi_goal_ = sector * std::round(phi_ / sector);
  bool lock = false;
  const KukaFrame k = kuka_from_transform(*Gb, &lock);
  enter(State::Track, "tracking; Gb " + format_kuka_frame(k, 1) + (lock ? " (gimbal lock in A,B,C)" : ""));
}

void PlannerNode::track(const arm_status_t& m) {
  const std::optional<Follow> f = follow(m);
  if (!f) return;
  // smoothstep's peak speed is 1.5 times its mean: the motion takes 1.5 d / v_peak.
  const double grip_T = std::max(cfg_.min_grip_s, 1.5 * grip_.X_GbGa.translation().norm() / cfg_.grip_speed_mps);
  // The rest of the turn about the part's axis may go into the approach, if it is taken up early in it.
  const bool aligned = std::abs(phi_goal_ - phi_) <= std::max(kAlignedRad, cfg_.align_rad_s * cfg_.turn_in_grip_fraction * grip_T);
  settled_ = aligned && !f->from_pose && f->pos_err_m < cfg_.at_gb_m && f->rot_err_rad < cfg_.at_gb_rad ? settled_ + 1 : 0;
  send_follow(*f, arm_command_t::GRIPPER_KEEP);
  if (settled_ >= cfg_.settle_samples && since_us(m.utime, track_start_utime_) >= us(cfg_.min_track_s)) {
    grip_T_ = grip_T;
    grip_start_utime_ = m.utime;
    enter(State::Grip, "gripping");
  }
}

void PlannerNode::grip(const arm_status_t& m) {
  const std::optional<Follow> f = follow(m);
  if (!f) return;
  const bool close = f->grip_t_s >= grip_T_ && std::abs(phi_goal_ - phi_) < kAlignedRad &&
                     (f->pos_err_m < cfg_.close_tolerance_m || f->grip_t_s >= grip_T_ + cfg_.close_timeout_s);
  send_follow(*f, close ? arm_command_t::GRIPPER_CLOSE : arm_command_t::GRIPPER_KEEP);
  if (!close) return;
  GraspEvent g;
  g.utime = m.utime;
  g.X_RG_target = f->command.X_RG;
  g.X_RG_measured = f->X_RGp;
  g.X_WGa = make_transform(rotation_exp(phi_goal_ * turn_axis_W_), Vec3::Zero()) * X_WGb_ * grip_.X_GbGa;
  g.turn_rad = phi_goal_;
  g.horizon_s = last_horizon_;
  g.blind_s = duration_s(f->age_us);
  grasps_.push_back(g);
  enter(State::Closing, "closing");
}

void PlannerNode::closing(const arm_status_t& m) {
  const std::optional<Follow> f = follow(m);
  if (!f) return;
  // CLOSE again on every sample until the arm reports its jaws shut: one lost command must not cost the part.
  send_follow(*f, m.gripper_closed ? arm_command_t::GRIPPER_KEEP : arm_command_t::GRIPPER_CLOSE);
  const std::int64_t waited = since_us(m.utime, state_utime_);
  if (!((waited >= us(cfg_.jaws_settle_s) && m.gripper_closed) || waited >= us(cfg_.jaws_timeout_s))) return;
  if (m.holding_part) {
    grasps_.back().held = true;
    lift_target_ = f->X_RGp;
    lift_target_.translation().z() += cfg_.lift_m;
    lift_utime_ = m.utime;
    lift_z0_ = f->X_RGp.translation().z();
    lift_start_ = lift_target_.translation();
    lift_velocity_ = Vec3::Zero();
    const double t = seconds(m.utime), dt = cfg_.feed_forward_dt_s;
    if (cfg_.lift_with_belt)
      if (const auto a = filtered_X_RW(t), b = filtered_X_RW(t + dt); a && b) lift_velocity_ = (b->translation() - a->translation()) / dt;
    enter(State::Lift, "lifting");
  } else {
    // Stopped here, the jaws would stand in the way of a part the belt keeps bringing: back out along
    // the approach, relative to where the jaws are now (the path that was clear coming in), opening them.
    lift_target_ = f->X_RGp * grip_.X_GbGa.inverse();
    enter(State::Retreat, "missed: the jaws closed on nothing; backing out");
  }
}

bool PlannerNode::track_to_lift_target(const arm_status_t& m, std::int8_t gripper) {
  ArmCommand c;
  c.mode = ArmMode::Track;
  c.X_RG = lift_target_;
  c.lin = cfg_.track;
  const Transform X_RG = msgs::from_lcm(m.X_RF, "X_RF") * cfg_.taught.X_FG;
  // LIFT moves on with the belt until the jaws are above the parts on it, for lift_follow_max_m at most,
  // and only where the arm reaches (the arm model's inverse from its joints now) inside the envelope.
  if (state_ == State::Lift && lift_velocity_.squaredNorm() > 0) {
    ArmCommand moved = c;
    moved.X_RG.translation() += lift_velocity_ * duration_s(since_us(m.utime, lift_utime_));
    moved.target_twist.head<3>() = lift_velocity_;
    lift_utime_ = m.utime;
    const bool below = X_RG.translation().z() < lift_z0_ + cfg_.lift_clear_m;
    const bool near = (moved.X_RG.translation() - lift_start_).head<2>().norm() <= cfg_.lift_follow_max_m;
    if (below && near && cfg_.envelope.violation(moved, arm_, cfg_.taught.X_FG).empty() &&
        arm_.inverse(moved.X_RG * cfg_.taught.X_FG.inverse(), Joints(Eigen::Map<const Joints>(m.q))).ok()) {
      lift_target_ = moved.X_RG;
      c = moved;
    } else {
      lift_velocity_ = Vec3::Zero();  // straight up from here
    }
  }
  send(c, gripper);
  return (X_RG.translation() - c.X_RG.translation()).norm() < cfg_.lift_reached_m;
}

void PlannerNode::retreat(const arm_status_t& m) {
  // OPEN every sample: jaws still closing when this began open too.
  const bool there = track_to_lift_target(m, arm_command_t::GRIPPER_OPEN);
  if (!m.gripper_closed && there) {
    enter(State::LookStart, "backed out: back to Look");
  } else if (since_us(m.utime, state_utime_) > us(cfg_.retreat_timeout_s)) {
    ++refused_;
    send_stop(arm_command_t::GRIPPER_OPEN);
    enter(State::LookStopping, "backing out did not get there: stopped, then to Look");
  }
}

void PlannerNode::lift(const arm_status_t& m) {
  if (track_to_lift_target(m, arm_command_t::GRIPPER_KEEP)) {
    send_stop();
    enter(State::LiftStopping);
  } else if (since_us(m.utime, state_utime_) > us(cfg_.lift_timeout_s)) {
    // Not there (a target the arm refuses, a part caught on something): stopped where it is, then to place.
    ++refused_;
    send_stop();
    enter(State::LiftStopping, "the lift did not get there in " + std::to_string(cfg_.lift_timeout_s).substr(0, 4) + " s: stopped, placing from here");
  }
}

void PlannerNode::lift_stopping(const arm_status_t& m) {
  if (!at_rest(m)) return;
  send_ptp(cfg_.q_place);
  enter(State::ToPlace, "placing");
}

void PlannerNode::to_place(const arm_status_t& m) {
  if (!ptp_done(m, cfg_.q_place)) return;
  send(ArmCommand{}, arm_command_t::GRIPPER_OPEN);  // HOLD, jaws open
  enter(State::Release, "released");
}

void PlannerNode::release(const arm_status_t& m) {
  // OPEN again on every sample until the arm reports its jaws open: a lost command must not leave the
  // part in the jaws or the jaws shut for the next part.
  if (m.gripper_closed) {
    send(ArmCommand{}, arm_command_t::GRIPPER_OPEN);
  } else if (since_us(m.utime, state_utime_) >= us(cfg_.release_s)) {
    enter(State::LookStart, "back to Look");
  }
}

void PlannerNode::hold(const arm_status_t& m) {
  // Watchdog or refusal: the arm was stopped. Fresh features again: resume; none for long while the
  // tracker is alive (it sees no part): give this part up and search again.
  if (measurement_fresh(m.utime) && good_in_row_ >= cfg_.resume_samples) {
    settled_ = 0;
    enter(State::Track, "features back: tracking again");
  } else if (since_us(m.utime, state_utime_) > us(cfg_.give_up_s) && since_us(m.utime, last_features_utime_) < us(cfg_.tracker_alive_s) &&
             at_rest(m) && !m.holding_part) {
    enter(State::LookStart, "part lost: back to Look");
  }
}

// The predicted path in grip status: the next second, every 0.1 s.
constexpr double kPathDt = 0.1;
constexpr int kPathPoints = 10;

void PlannerNode::publish_status(const arm_status_t& m, double t) {
  grip_status_t g{};
  g.utime = m.utime;
  g.seq = grip_seq_++;
  const std::int8_t phases[] = {grip_status_t::PHASE_SEARCH, grip_status_t::PHASE_TRACK, grip_status_t::PHASE_GRIP,
                                grip_status_t::PHASE_LIFT, grip_status_t::PHASE_PLACE, grip_status_t::PHASE_HOLD};
  g.phase = phases[static_cast<int>(phase())];
  msgs::to_lcm(predicted_X_RW(t).value_or(Transform::Identity()), g.X_RW_pred);
  const Transform X_RGp = msgs::from_lcm(m.X_RF, "X_RF") * cfg_.taught.X_FG;
  msgs::to_lcm(X_RGp.inverse() * last_target_, g.X_GpGb);
  g.pos_err_m = (X_RGp.translation() - last_target_.translation()).norm();
  g.rot_err_rad = rotation_distance(X_RGp.linear(), last_target_.linear());
  g.features_seq = meas_seq_;
  g.horizon_s = last_horizon_;
  g.message = message_;
  if (phase() == Phase::Track || phase() == Phase::Grip) {
    g.path_dt_s = kPathDt;
    for (const Vec3& p : predicted_path(t, kPathDt, kPathPoints)) g.path_p_R.push_back({p.x(), p.y(), p.z()});
  }
  g.num_path = static_cast<std::int32_t>(g.path_p_R.size());
  msgs::publish(lcm_, cfg_.auth, cfg_.channels.grip_status(), g);
}

}  // namespace vgrip::nodes
