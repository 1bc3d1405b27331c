// The planner's aim while it follows a part: the part predicted to the moment a command acts, the loop
// equation (15a) or (15b) on it, the grip's turn and its Gb -> Ga progress, and the checks that refuse
// what the arm cannot do before anything is sent (PlannerNode::follow).
#include <algorithm>
#include <chrono>
#include <cmath>

#include "vgrip/geometry/rotation.hpp"
#include "vgrip/msgs/convert.hpp"
#include "vgrip/runtime/inbox.hpp"
#include "planner_time.hpp"
#include "vgrip/nodes/planner_node.hpp"

namespace vgrip::nodes {

using namespace planner_time;

namespace {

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

}  // namespace

std::optional<Transform> PlannerNode::before_grip(double t, const Transform& X_RF_now, bool* from_pose) const {
  const Transform X_RC1p = X_RF_now * cfg_.taught.X_FC1, X_RGp = X_RF_now * cfg_.taught.X_FG;
  if (from_pose) *from_pose = false;
  const auto exterior = [&]() -> std::optional<Transform> {
    const std::optional<Transform> X_RW = predicted_X_RW(t);
    if (!X_RW) return std::nullopt;
    return grip_exterior(grip_, X_RC1p.inverse() * on_rest_plane(*X_RW), X_RGp).X_RGb;  // eq. (15a)
  };
  if (cfg_.method == GripMethod::Exterior15a) return exterior();
  // A part entering the views shows both cameras three taught features only some frames after its pose:
  // the arm follows the pose meanwhile (a fast part would run out of the narrow views while it waits), and
  // settles on (15b) alone. The approach never runs on it.
  const auto acquiring = [&]() -> std::optional<Transform> {
    if (!from_pose || !(state_ == State::Search || state_ == State::Track)) return std::nullopt;
    *from_pose = true;
    return exterior();
  };
  TaughtGrip g = grip_;
  g.p_C1.clear();
  std::vector<Vec3> p_C1p;
  const Transform X_C1pR = X_RC1p.inverse();
  // Each feature as filtered at its last measurement, carried on by the part's predicted rigid motion:
  // extrapolating every point on its own velocity would bend the part (a 0.3 mm/s velocity error over
  // a 1 s blind approach tilts a 40 mm tag by 0.4 deg).
  const std::optional<Transform> X_RW_t = cfg_.predict ? filtered_X_RW(t) : std::nullopt;
  for (std::size_t i = 0; i < cfg_.taught.point_ids.size(); ++i) {
    const int id = cfg_.taught.point_ids[i];
    std::optional<Vec3> p_R;
    if (cfg_.predict) {
      const PointFilter& f = points_.at(id);
      const auto X_RW_tf = point_X_RW_.find(id);
      if (f.active(meas_t_) && X_RW_tf != point_X_RW_.end() && X_RW_t)
        p_R = *X_RW_t * X_RW_tf->second.inverse() * *f.predict(f.last_time());
    } else if (auto it = meas_p_R_.find(id); it != meas_p_R_.end()) {
      p_R = it->second;
    }
    if (!p_R) continue;
    g.p_C1.push_back(cfg_.taught.p_C1[i]);
    p_C1p.push_back(X_C1pR * *p_R);
  }
  if (p_C1p.size() < 3) return acquiring();
  const RelativeGrip rg = grip_relative(g, p_C1p, X_RGp);  // eq. (15b)
  if (!rg.ok()) return acquiring();
  if (!cfg_.rest_normal_R) return rg.targets.X_RGb;
  // On the rest plane: the part's motion from the taught one, D_R = X_RC1p * X_C1pC1 * X_C1R(look) (what
  // takes each taught point to where it is now), kept to the plane's motions as in (15a).
  const Transform X_RC1_look = cfg_.taught.X_RF_look * cfg_.taught.X_FC1;
  const Transform X_RW_look = cfg_.taught.X_RW_look();
  const Transform X_RW_now = on_rest_plane(X_RC1p * rg.camera_motion.X.inverse() * X_RC1_look.inverse() * X_RW_look);
  const Transform X_C1C1p = X_RC1_look.inverse() * X_RW_look * X_RW_now.inverse() * X_RC1p;
  return grip_relative(grip_, X_C1C1p, X_RGp).X_RGb;
}


std::optional<PlannerNode::Follow> PlannerNode::follow(const arm_status_t& m) {
  Follow f;
  f.t0 = Clock::now();
  // The command is stamped with the node's now (send: the newest message taken, this status included),
  // and the arm takes its target as of that instant. So the target is for that instant too, which may be
  // later than the status answered: a conveyor sample can come after it (over RSI, the simulator's samples
  // and the arm node's statuses come from two processes).
  f.utime = clock_.now();
  // Take up the turn for the time since the last command: the rate the twist below feeds forward.
  if (turn_utime_) {
    const double step = cfg_.align_rad_s * duration_s(since_us(f.utime, *turn_utime_));
    phi_ = std::abs(phi_goal_ - phi_) <= step ? phi_goal_ : phi_ + std::copysign(step, phi_goal_ - phi_);
    turn_utime_.reset();
  }
  const double t = seconds(f.utime);
  const Transform X_RF = msgs::from_lcm(m.X_RF, "X_RF");
  f.X_RGp = X_RF * cfg_.taught.X_FG;
  f.age_us = since_us(f.utime, meas_utime_);
  const double limit_s = state_ == State::Track ? cfg_.max_feature_age_s : cfg_.max_blind_s;
  if (!have_meas_ || f.age_us > us(limit_s)) {
    watchdog_hold("watchdog: features " + std::to_string(f.age_us / 1000) + " ms old: arm held");
    return std::nullopt;
  }
  // Alignment turn and the grip's progress.
  const double phi_rate = phi_ == phi_goal_ ? 0.0 : std::copysign(cfg_.align_rad_s, phi_goal_ - phi_);
  f.grip_t_s = state_ == State::Track ? 0.0 : duration_s(since_us(f.utime, grip_start_utime_));
  const double u = f.grip_t_s / grip_T_;
  const double s = state_ == State::Track ? 0.0 : smoothstep(u);
  const double s_rate = state_ == State::Track || f.grip_t_s >= grip_T_ ? 0.0 : 6 * u * (1 - u) / grip_T_;
  const double lookahead_s = cfg_.predict ? cfg_.lookahead_s : 0.0;
  const double t_act = t + lookahead_s;
  const auto target = [&](double tt, double phi, double ss) -> std::optional<Transform> {
    bool from_pose = false;
    const std::optional<Transform> Gb = before_grip(tt, X_RF, &from_pose);
    f.from_pose = f.from_pose || from_pose;
    if (!Gb) return std::nullopt;
    const Transform turn = X_WGb_.inverse() * make_transform(rotation_exp(phi * turn_axis_W_), Vec3::Zero()) * X_WGb_;
    return *Gb * turn * partial(grip_.X_GbGa, ss);
  };
  const std::optional<Transform> X = target(t_act, phi_, s);
  if (!X) {
    watchdog_hold("too few features for the loop equation: arm held");
    return std::nullopt;
  }
  ArmCommand& c = f.command;
  c.mode = ArmMode::Track;
  c.X_RG = *X;
  c.lin = cfg_.track;
  if (cfg_.predict) {
    const double dt = cfg_.feed_forward_dt_s;
    // The approach's share of the twist is kept small enough that the arm, extrapolating it for as long
    // as it does without news (a planner killed in the blind approach), does not run the jaws past Ga.
    const double s_ff = std::min(s_rate, (1.0 - s) / kTrackExtrapolationS);
    const std::optional<Transform> X2 = target(t_act + dt, phi_ + phi_rate * dt, s + s_ff * dt);
    if (X2) {
      c.target_twist.head<3>() = (X2->translation() - X->translation()) / dt;
      c.target_twist.tail<3>() = rotation_log(X2->linear() * X->linear().transpose()) / dt;
    }
  }
  // Refuse what the arm cannot do before sending it.
  const IkResult ik = arm_.inverse(*X * cfg_.taught.X_FG.inverse(), Joints(Eigen::Map<const Joints>(m.q)));
  const std::string lim = ik.ok() ? arm_.limits().violation(ik.q) : std::string();
  // A part faster than the arm may follow (a belt sped up beyond the TRACK limits) is given up too.
  const double v = c.target_twist.head<3>().norm(), w = c.target_twist.tail<3>().norm();
  // Reach first (the part rides out of reach or into a joint limit), then the cell's envelope, then speed.
  std::string refusal;
  if (!ik.ok() || !lim.empty()) {
    refusal = std::string("target refused: ") + (ik.ok() ? lim : to_string(ik.status) + std::string(": ") + ik.message);
  } else if (const std::string out = cfg_.envelope.tcp_violation(X->translation()); !out.empty()) {
    refusal = "target refused: outside the envelope: " + out;
  } else if (v > cfg_.max_track_fraction * cfg_.track.v || w > cfg_.max_track_fraction * cfg_.track.w) {
    const bool turning = !(v > cfg_.max_track_fraction * cfg_.track.v);  // the message names the limit passed
    refusal = "target refused: the part " + std::string(turning ? "turns" : "moves") + " at " +
              std::to_string(turning ? w : v).substr(0, 4) + (turning ? " rad/s" : " m/s") + ", beyond " +
              std::to_string(static_cast<int>(std::lround(cfg_.max_track_fraction * 100))) + " % of the TRACK limit";
  }
  if (!refusal.empty()) {  // give the part up, stop, back to Look
    ++refused_;
    enter(State::LookStart, refusal);
    return std::nullopt;
  }
  last_horizon_ = duration_s(f.age_us) + lookahead_s;
  last_target_ = *X;
  f.pos_err_m = (f.X_RGp.translation() - X->translation()).norm();
  f.rot_err_rad = rotation_distance(f.X_RGp.linear(), X->linear());
  return f;
}

void PlannerNode::send_follow(const Follow& f, std::int8_t gripper) {
  send(f.command, gripper);
  if (meas_latency_open_) {
    latency_ms_.push_back(meas_compute_ms_ + ms_since(f.t0));
    meas_latency_open_ = false;
  }
  turn_utime_ = f.utime;
}

}  // namespace vgrip::nodes
