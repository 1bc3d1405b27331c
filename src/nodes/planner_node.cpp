#include "vgrip/nodes/planner_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "vgrip/geometry/kuka.hpp"
#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"

namespace vgrip::nodes {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
double seconds(std::int64_t utime) { return static_cast<double>(utime) * 1e-6; }

/// Screw-free interpolation of a relative motion: position linear, rotation along its axis.
Transform partial(const Transform& X, double s) {
  Transform Y = Transform::Identity();
  Y.linear() = rotation_exp(s * rotation_log(X.linear()));
  Y.translation() = s * X.translation();
  return Y;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

constexpr double kTwistDt = 0.01;  // s, finite difference for the feed-forward twist
}  // namespace

const char* to_string(GripMethod m) { return m == GripMethod::Exterior15a ? "15a" : "15b"; }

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

PointFilterConfig PlannerNodeConfig::belt_point_filter() {
  PointFilterConfig c;
  c.process_sigma = 0.005;  // a belt runs steadily: little process noise, long memory
  c.measurement_sigma = 0.3e-3;
  return c;
}

PoseFilterConfig PlannerNodeConfig::belt_pose_filter() {
  PoseFilterConfig c;
  c.position = belt_point_filter();
  c.rotation_sigma = 2e-3;
  c.angular_process_sigma = 0.02;
  c.initial_angular_velocity_sigma = 0.1;  // a belt carries parts without turning them, unless they show it
  return c;
}

PlannerNode::PlannerNode(lcm::LCM& lcm, const PlannerNodeConfig& cfg)
    : lcm_(lcm),
      cfg_(cfg),
      grip_(cfg.taught.grip()),
      X_WGb_(grip_.X_C1W.inverse() * grip_.X_C1G * grip_.X_GGb),
      arm_(cfg.geometry, cfg.limits),
      pose_(cfg.pose_filter) {
  cfg.envelope.validate();
  if (cfg.method == GripMethod::Relative15b && cfg.taught.p_C1.size() < 3)
    throw std::invalid_argument("planner: (15b) needs at least 3 taught points, the taught cell has " +
                                std::to_string(cfg.taught.p_C1.size()));
  if (cfg.taught.point_ids.size() != cfg.taught.p_C1.size())
    throw std::invalid_argument("planner: taught point ids and points differ in number");
  for (int id : cfg.taught.point_ids) points_.emplace(id, PointFilter(cfg.point_filter));
  InboxConfig ic;
  ic.accept_restarts = true;  // a tracker or arm driver that restarts is taken back
  features_in_ = std::make_unique<Inbox<features_t>>(lcm, cfg.channels.features(), health_, clock_,
                                                     [this](const features_t& m) { on_features(m); }, ic);
  status_in_ = std::make_unique<Inbox<arm_status_t>>(lcm, cfg.channels.arm_status(), health_, clock_,
                                                     [this](const arm_status_t& m) { on_status(m); }, ic);
}

std::optional<Transform> PlannerNode::predicted_X_RW(double t) const {
  if (!have_meas_) return std::nullopt;
  if (!cfg_.predict) return meas_X_RW_;
  return pose_.predict(std::max(t, pose_.last_time()));
}

void PlannerNode::on_features(const features_t& m) {
  const auto t0 = Clock::now();
  const double t = seconds(m.utime);
  // From GRIP on the approach is blind by design: the cameras come closer than their working range and
  // the part leaves their view, and a biased last measurement would corrupt the velocity that carries the
  // prediction to the grasp. The predictor keeps what TRACK taught it.
  const bool listening = step_ == Step::Search || step_ == Step::Track || step_ == Step::Hold;
  const bool good = m.has_pose && m.status == features_t::STATUS_OK && m.quality >= cfg_.min_quality;
  last_features_t_ = t;  // the tracker is alive, whatever it saw
  // (In LIFT the planner streams nothing without arm status, and the arm's own TRACK watchdog stops it.)
  const bool following = step_ == Step::Track || step_ == Step::Grip || step_ == Step::Closing;
  if (following && t - last_status_t_ > cfg_.max_status_age_s) {
    return watchdog_hold("watchdog: no arm status for " + std::to_string(static_cast<int>((t - last_status_t_) * 1e3)) +
                         " ms: arm told to stop, held");
  }
  if (!listening) return;
  if (!good) {
    good_in_row_ = 0;
    return;
  }
  const Transform X_RC1 = msgs::from_lcm(m.X_RF, "X_RF") * cfg_.taught.X_FC1;
  const Transform X_RW = X_RC1 * msgs::from_lcm(m.X_C1W, "X_C1W");
  // The tracker's covariance is of the right perturbation X_C1W * exp(xi): the same xi perturbs X_RW.
  const Mat6 cov = Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(m.cov_X_C1W);
  const bool has_cov = cov.diagonal().minCoeff() > 0;
  const UpdateResult r = pose_.update(t, X_RW, has_cov ? &cov : nullptr);
  if (r != UpdateResult::Accepted && r != UpdateResult::Dropped) {
    good_in_row_ = 0;
    return;
  }
  for (const feature_t& f : m.features) {
    auto it = points_.find(f.id);
    if (it == points_.end() || !f.seen_c1 || !f.seen_c2 || !(f.p_C1[2] > 0)) continue;
    const Vec3 p_R = X_RC1 * Vec3(f.p_C1[0], f.p_C1[1], f.p_C1[2]);
    const Mat3 c_C1 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(f.cov_C1);
    const Mat3 c_R = X_RC1.linear() * c_C1 * X_RC1.linear().transpose();
    it->second.update(t, p_R, c_C1.trace() > 0 ? &c_R : nullptr);
    meas_p_R_[f.id] = p_R;
  }
  ++good_in_row_;
  have_meas_ = true;
  meas_t_ = t;
  meas_X_RW_ = X_RW;
  meas_seq_ = m.seq;
  meas_compute_ms_ = m.processing_ms + ms_since(t0);
  meas_latency_open_ = true;
}

bool PlannerNode::measurement_fresh(double t) const { return have_meas_ && t - meas_t_ <= cfg_.max_feature_age_s; }

std::optional<Transform> PlannerNode::before_grip(double t, const Transform& X_RF_now) const {
  const Transform X_RC1p = X_RF_now * cfg_.taught.X_FC1, X_RGp = X_RF_now * cfg_.taught.X_FG;
  if (cfg_.method == GripMethod::Exterior15a) {
    const std::optional<Transform> X_RW = predicted_X_RW(t);
    if (!X_RW) return std::nullopt;
    return grip_exterior(grip_, X_RC1p.inverse() * *X_RW, X_RGp).X_RGb;  // eq. (15a)
  }
  TaughtGrip g = grip_;
  g.p_C1.clear();
  std::vector<Vec3> p_C1p;
  const Transform X_C1pR = X_RC1p.inverse();
  // Each feature as filtered at its last measurement, carried on by the part's predicted rigid motion:
  // extrapolating every point on its own velocity would bend the part (a 0.3 mm/s velocity error over
  // a 1 s blind approach tilts a 40 mm tag by 0.4 deg).
  const std::optional<Transform> X_RW_t = cfg_.predict ? pose_.predict(std::max(t, pose_.last_time())) : std::nullopt;
  for (std::size_t i = 0; i < cfg_.taught.point_ids.size(); ++i) {
    const int id = cfg_.taught.point_ids[i];
    std::optional<Vec3> p_R;
    if (cfg_.predict) {
      const PointFilter& f = points_.at(id);
      const double tf = f.last_time();
      const std::optional<Transform> X_RW_tf = pose_.predict(std::max(tf, pose_.last_time()));
      if (f.active(meas_t_) && X_RW_tf && X_RW_t) p_R = *X_RW_t * X_RW_tf->inverse() * *f.predict(tf);
    } else if (auto it = meas_p_R_.find(id); it != meas_p_R_.end()) {
      p_R = it->second;
    }
    if (!p_R) continue;
    g.p_C1.push_back(cfg_.taught.p_C1[i]);
    p_C1p.push_back(X_C1pR * *p_R);
  }
  if (p_C1p.size() < 3) return std::nullopt;
  const RelativeGrip rg = grip_relative(g, p_C1p, X_RGp);  // eq. (15b)
  if (!rg.ok()) return std::nullopt;
  return rg.targets.X_RGb;
}

void PlannerNode::send(ArmCommand c, std::int8_t gripper) {
  // The last check before the wire: nothing outside the envelope leaves the planner (a stop goes instead).
  if (const std::string e = cfg_.envelope.violation(c, arm_, cfg_.taught.X_FG); !e.empty()) {
    ++refused_;
    message_ = std::string(to_string(c.mode)) + " not sent, outside the envelope: " + e + "; arm stopped";
    c = ArmCommand{};
    c.mode = ArmMode::Stop;
    gripper = arm_command_t::GRIPPER_KEEP;
  }
  arm_command_t m = msgs::to_lcm(c, clock_.now_utime, cmd_seq_++);
  m.gripper = gripper;
  m.features_seq = meas_seq_;
  m.features_utime = have_meas_ ? static_cast<std::int64_t>(std::llround(meas_t_ * 1e6)) : 0;
  m.horizon_s = last_horizon_;
  if (cfg_.command_key) msgs::sign(m, *cfg_.command_key);
  msgs::publish(lcm_, cfg_.channels.arm_command(), m);
  if (c.mode != ArmMode::Track) sent_seq_ = m.seq;
  // A one-shot command (PTP, STOP, HOLD) is sent again until the arm reports it; a streamed TRACK
  // command is followed by the next one anyway, and supersedes any one-shot before it.
  unacked_.reset();
  if (c.mode != ArmMode::Track) unacked_ = m, unacked_sent_utime_ = m.utime;
}

void PlannerNode::watchdog_hold(const std::string& why) {
  ArmCommand stop;
  stop.mode = ArmMode::Stop;
  send(stop);
  ++watchdog_holds_;
  enter(Step::Hold, why);
}

void PlannerNode::resend_unacked(const arm_status_t& m) {
  if (!unacked_) return;
  if (m.command_seq >= unacked_->seq) return unacked_.reset();
  if (m.utime - unacked_sent_utime_ < kResendUs) return;
  // The same seq (the arm drops it as a duplicate if the first one did arrive), stamped and signed anew.
  arm_command_t again = *unacked_;
  again.utime = clock_.now_utime;
  if (cfg_.command_key) msgs::sign(again, *cfg_.command_key);
  msgs::publish(lcm_, cfg_.channels.arm_command(), again);
  unacked_sent_utime_ = m.utime;
  ++resent_;
}

bool PlannerNode::ptp_done(const arm_status_t& m, const Joints& target) const {
  if (m.command_seq < sent_seq_ || m.mode != arm_command_t::MODE_HOLD) return false;
  Joints q;
  for (int i = 0; i < 6; ++i) q[i] = m.q[i];
  return (q - target).cwiseAbs().maxCoeff() < 2e-3;
}

void PlannerNode::enter(Step s, const std::string& why) {
  step_ = s;
  if (!why.empty()) message_ = why;
  switch (s) {
    case Step::GoLook:
    case Step::Search: phase_ = Phase::Search; break;
    case Step::Track: phase_ = Phase::Track; break;
    case Step::Grip:
    case Step::Closing: phase_ = Phase::Grip; break;
    case Step::Lift:
    case Step::StopLift: phase_ = Phase::Lift; break;
    case Step::ToPlace:
    case Step::Release: phase_ = Phase::Place; break;
    case Step::Hold: phase_ = Phase::Hold; break;
  }
  step_t_ = seconds(clock_.now_utime);
  if (s == Step::GoLook) look_stage_ = LookStage::Start;
}

void PlannerNode::start_part() {
  // The grip's turn about the part's axis: from where the gripper is now to the taught grip (or the
  // nearest symmetric one), taken up gradually so the cameras stay on the part.
  phi_ = phi_goal_ = 0;
  track_start_t_ = seconds(clock_.now_utime);
  settled_ = 0;
}

void PlannerNode::on_status(const arm_status_t& m) {
  const double t = seconds(m.utime);
  last_status_t_ = t;
  // Command seq from the message clock at start: a restarted planner's commands stay newer than its
  // last ones, so the arm, which takes only increasing seq, accepts them (and never a replay).
  if (cmd_seq_ == 0) cmd_seq_ = std::max<std::int64_t>(1, m.utime);
  resend_unacked(m);
  const Transform X_RF = msgs::from_lcm(m.X_RF, "X_RF");
  const bool at_rest = m.mode == arm_command_t::MODE_HOLD && m.command_seq >= sent_seq_;
  switch (step_) {
    case Step::GoLook:
      if (look_stage_ == LookStage::Start && m.holding_part) {  // (re)started with a part in the jaws: put it down first
        ArmCommand stop;
        stop.mode = ArmMode::Stop;
        send(stop);
        enter(Step::StopLift, "a part in the jaws: placing it first");
      } else if (look_stage_ == LookStage::Start && m.mode != arm_command_t::MODE_HOLD) {  // PTP needs the arm at rest
        ArmCommand stop;
        stop.mode = ArmMode::Stop;
        send(stop);
        look_stage_ = LookStage::Stopping;
      } else if (look_stage_ == LookStage::Start || (look_stage_ == LookStage::Stopping && at_rest)) {
        ArmCommand ptp;
        ptp.mode = ArmMode::Ptp;
        ptp.joint_target = true;
        ptp.q = cfg_.taught.q_look;
        ptp.speed_fraction = cfg_.ptp_speed_fraction;
        send(ptp);
        look_stage_ = LookStage::Moving;
      } else if (look_stage_ == LookStage::Moving) {
        if (ptp_done(m, cfg_.taught.q_look)) {
          pose_.reset();
          for (auto& [id, f] : points_) f.reset();
          meas_p_R_.clear();
          have_meas_ = false;
          good_in_row_ = 0;
          enter(Step::Search, "at Look, searching");
        } else if (at_rest) {
          ++refused_;
          enter(Step::Hold, "the arm did not reach Look (PTP refused?)");
        }
      }
      break;
    case Step::Search:
      if (measurement_fresh(t) && good_in_row_ >= cfg_.acquire_samples) {
        start_part();
        // Initial turn: the taught Gb turned about the part's z to match the current gripper.
        if (const std::optional<Transform> Gb = before_grip(t, X_RF)) {
          const Vec3 axis_Gb = X_WGb_.linear().transpose() * Vec3::UnitZ();
          const Mat3 R_GbGp = Gb->linear().transpose() * (X_RF * cfg_.taught.X_FG).linear();
          phi_ = rotation_log(R_GbGp).dot(axis_Gb);
          const double sector = 2 * M_PI / cfg_.taught.symmetry;
          phi_goal_ = sector * std::round(phi_ / sector);
          bool lock = false;
          const KukaFrame k = kuka_from_transform(*Gb, &lock);
          enter(Step::Track, "tracking; Gb " + format_kuka_frame(k, 1) + (lock ? " (gimbal lock in A,B,C)" : ""));
        }
      }
      break;
    case Step::Track:
    case Step::Grip:
    case Step::Closing:
      track_sample(m, t);
      break;
    case Step::Lift: {
      ArmCommand c;
      c.mode = ArmMode::Track;
      c.X_RG = lift_target_;
      c.lin = cfg_.track;
      send(c);
      if (((X_RF * cfg_.taught.X_FG).translation() - lift_target_.translation()).norm() < 0.005) {
        ArmCommand stop;
        stop.mode = ArmMode::Stop;
        send(stop);
        enter(Step::StopLift);
      }
      break;
    }
    case Step::StopLift:
      if (at_rest) {
        ArmCommand ptp;
        ptp.mode = ArmMode::Ptp;
        ptp.joint_target = true;
        ptp.q = cfg_.q_place;
        ptp.speed_fraction = cfg_.ptp_speed_fraction;
        send(ptp);
        enter(Step::ToPlace, "placing");
      }
      break;
    case Step::ToPlace:
      if (ptp_done(m, cfg_.q_place)) {
        ArmCommand hold;
        send(hold, arm_command_t::GRIPPER_OPEN);
        enter(Step::Release, "released");
      }
      break;
    case Step::Release:
      // OPEN again on every sample until the arm reports its jaws open: a lost command must not leave the
      // part in the jaws or the jaws shut for the next part.
      if (m.gripper_closed) {
        ArmCommand hold;
        send(hold, arm_command_t::GRIPPER_OPEN);
      } else if (t - step_t_ >= cfg_.release_s) {
        enter(Step::GoLook, "back to Look");
      }
      break;
    case Step::Hold:
      // Watchdog or refusal: the arm was stopped. Fresh features again: resume; none for long while the
      // tracker is alive (it sees no part): give this part up and search again.
      if (measurement_fresh(t) && good_in_row_ >= 2) {
        settled_ = 0;
        enter(Step::Track, "features back: tracking again");
      } else if (t - step_t_ > cfg_.give_up_s && t - last_features_t_ < 0.2 && at_rest && !m.holding_part) {
        enter(Step::GoLook, "part lost: back to Look");
      }
      break;
  }
  if (last_health_utime_ == INT64_MIN || m.utime - last_health_utime_ >= 1000000) {
    msgs::publish(lcm_, cfg_.channels.health(), health_.to_lcm(m.utime, health_seq_++));
    last_health_utime_ = m.utime;
  }
  if (last_grip_status_utime_ == INT64_MIN || m.utime - last_grip_status_utime_ >= 20000) {  // 50 Hz
    publish_status(m, t);
    last_grip_status_utime_ = m.utime;
  }
}

void PlannerNode::track_sample(const arm_status_t& m, double t) {
  const auto t0 = Clock::now();
  const Transform X_RF = msgs::from_lcm(m.X_RF, "X_RF");
  const Transform X_RGp = X_RF * cfg_.taught.X_FG;
  const double age = t - meas_t_;
  const double limit = step_ == Step::Track ? cfg_.max_feature_age_s : cfg_.max_blind_s;
  if (!have_meas_ || age > limit) {
    return watchdog_hold("watchdog: features " + std::to_string(static_cast<int>(age * 1e3)) + " ms old: arm held");
  }
  // Alignment turn and the grip's progress.
  const double phi_rate = phi_ == phi_goal_ ? 0.0 : std::copysign(cfg_.align_rad_s, phi_goal_ - phi_);
  const double grip_t = step_ == Step::Track ? 0.0 : t - grip_start_t_;
  const double s = step_ == Step::Track ? 0.0 : smoothstep(grip_t / grip_T_);
  const double s_rate = step_ == Step::Track || grip_t >= grip_T_
                            ? 0.0
                            : 6 * (grip_t / grip_T_) * (1 - grip_t / grip_T_) / grip_T_;
  const double t_act = cfg_.predict ? t + cfg_.lookahead_s : t;
  const auto target = [&](double tt, double phi, double ss) -> std::optional<Transform> {
    const std::optional<Transform> Gb = before_grip(tt, X_RF);
    if (!Gb) return std::nullopt;
    const Transform turn = X_WGb_.inverse() * make_transform(rotation_exp(Vec3(0, 0, phi)), Vec3::Zero()) * X_WGb_;
    return *Gb * turn * partial(grip_.X_GbGa, ss);
  };
  const std::optional<Transform> X = target(t_act, phi_, s);
  if (!X) {
    return watchdog_hold("too few features for the loop equation: arm held");
  }
  ArmCommand c;
  c.mode = ArmMode::Track;
  c.X_RG = *X;
  c.lin = cfg_.track;
  if (cfg_.predict) {
    const std::optional<Transform> X2 = target(t_act + kTwistDt, phi_ + phi_rate * kTwistDt, s + s_rate * kTwistDt);
    if (X2) {
      c.target_twist.head<3>() = (X2->translation() - X->translation()) / kTwistDt;
      c.target_twist.tail<3>() = rotation_log(X2->linear() * X->linear().transpose()) / kTwistDt;
    }
  }
  // Refuse what the arm cannot do before sending it.
  const IkResult ik = arm_.inverse(*X * cfg_.taught.X_FG.inverse(), Joints(Eigen::Map<const Joints>(m.q)));
  const std::string lim = ik.ok() ? arm_.limits().violation(ik.q) : std::string();
  // A part faster than the arm may follow (a belt sped up beyond the TRACK limits): give it up too.
  const bool too_fast = c.target_twist.head<3>().norm() > 0.9 * cfg_.track.v || c.target_twist.tail<3>().norm() > 0.9 * cfg_.track.w;
  if (too_fast) {
    ++refused_;
    enter(Step::GoLook, "target refused: the part moves at " +
                            std::to_string(c.target_twist.head<3>().norm()).substr(0, 4) + " m/s, beyond 90 % of the TRACK limit");
    return;
  }
  if (!ik.ok() || !lim.empty()) {  // the part rides out of reach (or into a limit): give it up, stop, back to Look
    ++refused_;
    enter(Step::GoLook, std::string("target refused: ") + (ik.ok() ? lim : to_string(ik.status) + std::string(": ") + ik.message));
    return;
  }
  const std::string out = cfg_.envelope.tcp_violation(X->translation());
  if (!out.empty()) {  // the part rides out of the cell's envelope: the same
    ++refused_;
    enter(Step::GoLook, "target refused: outside the envelope: " + out);
    return;
  }
  last_horizon_ = t_act - meas_t_;
  last_target_ = *X;
  bool close = false;
  const double pos_err = (X_RGp.translation() - X->translation()).norm();
  const double rot_err = rotation_distance(X_RGp.linear(), X->linear());
  if (step_ == Step::Track) {
    const bool aligned = std::abs(phi_goal_ - phi_) < 1e-9;
    settled_ = aligned && pos_err < cfg_.at_gb_m && rot_err < cfg_.at_gb_rad ? settled_ + 1 : 0;
  } else if (step_ == Step::Grip && grip_t >= grip_T_ &&
             (pos_err < cfg_.close_tolerance_m || grip_t >= grip_T_ + cfg_.close_timeout_s)) {
    close = true;
  }
  // CLOSE again on every sample until the arm reports its jaws shut: one lost command must not cost the part.
  const bool closing = close || (step_ == Step::Closing && !m.gripper_closed);
  send(c, closing ? arm_command_t::GRIPPER_CLOSE : arm_command_t::GRIPPER_KEEP);
  if (meas_latency_open_) {
    latency_ms_.push_back(meas_compute_ms_ + ms_since(t0));
    meas_latency_open_ = false;
  }
  // Next sample's turn.
  const double step = cfg_.align_rad_s * 0.004;
  phi_ = std::abs(phi_goal_ - phi_) <= step ? phi_goal_ : phi_ + std::copysign(step, phi_goal_ - phi_);
  if (step_ == Step::Track && settled_ >= cfg_.settle_samples && t - track_start_t_ >= cfg_.min_track_s) {
    const double d = grip_.X_GbGa.translation().norm();
    grip_T_ = std::max(0.3, 1.5 * d / cfg_.grip_speed_mps);
    grip_start_t_ = t;
    enter(Step::Grip, "gripping");
  } else if (close) {
    GraspEvent g;
    g.utime = m.utime;
    g.X_RG_target = *X;
    g.X_RG_measured = X_RGp;
    g.X_WGa = make_transform(rotation_exp(Vec3(0, 0, phi_goal_)), Vec3::Zero()) * X_WGb_ * grip_.X_GbGa;
    g.turn_rad = phi_goal_;
    g.horizon_s = last_horizon_;
    g.blind_s = age;
    grasps_.push_back(g);
    enter(Step::Closing, "closing");
  } else if (step_ == Step::Closing && ((t - step_t_ >= 0.05 && m.gripper_closed) || t - step_t_ >= cfg_.jaws_timeout_s)) {
    if (m.holding_part) {
      grasps_.back().held = true;
      lift_target_ = X_RGp;
      lift_target_.translation().z() += cfg_.lift_m;
      enter(Step::Lift, "lifting");
    } else {
      ArmCommand stop;
      stop.mode = ArmMode::Stop;
      send(stop, arm_command_t::GRIPPER_OPEN);
      enter(Step::Release, "missed: the jaws closed on nothing");
    }
  }
}

void PlannerNode::publish_status(const arm_status_t& m, double t) {
  grip_status_t g{};
  g.utime = m.utime;
  g.seq = grip_seq_++;
  const std::int8_t phases[] = {grip_status_t::PHASE_SEARCH, grip_status_t::PHASE_TRACK, grip_status_t::PHASE_GRIP,
                                grip_status_t::PHASE_LIFT, grip_status_t::PHASE_PLACE, grip_status_t::PHASE_HOLD};
  g.phase = phases[static_cast<int>(phase_)];
  msgs::to_lcm(predicted_X_RW(t).value_or(Transform::Identity()), g.X_RW_pred);
  const Transform X_RGp = msgs::from_lcm(m.X_RF, "X_RF") * cfg_.taught.X_FG;
  msgs::to_lcm(X_RGp.inverse() * last_target_, g.X_GpGb);
  g.pos_err_m = (X_RGp.translation() - last_target_.translation()).norm();
  g.rot_err_rad = rotation_distance(X_RGp.linear(), last_target_.linear());
  g.features_seq = meas_seq_;
  g.horizon_s = last_horizon_;
  g.message = message_;
  msgs::publish(lcm_, cfg_.channels.grip_status(), g);
}

}  // namespace vgrip::nodes
