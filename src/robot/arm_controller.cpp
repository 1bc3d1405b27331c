#include "vgrip/robot/arm_controller.hpp"

#include <algorithm>
#include <cmath>

#include "vgrip/geometry/rotation.hpp"

namespace vgrip {

ArmController::ArmController(const ArmModel& model, const Transform& X_FG, double dt, const Envelope& envelope)
    : model_(model), X_FG_(X_FG), dt_(dt), envelope_(envelope) {
  envelope_.validate();
  current_.q = ArmModel::home();
  current_.qd.setZero();
}

void ArmController::reset(const Joints& q) {
  before_.valid = false;
  current_.q = q;
  current_.qd.setZero();
  hold("");
  status_.mode = ArmMode::Hold;
}

void ArmController::hold(const std::string& why) {
  status_.mode = ArmMode::Stop;  // decelerate to rest, then hold
  status_.refused = !why.empty();
  status_.message = why;
  ptp_.reset();
  lin_ = {};
}

bool ArmController::command(const ArmCommand& cmd, const Joints& q_measured, double age_s) {
  before_.valid = false;  // a new motion: the last step is not undone into it
  if (status_.mode == ArmMode::Hold && current_.qd.isZero()) current_.q = q_measured;
  status_.refused = false;
  status_.message.clear();
  const Transform X_RF = cmd.X_RG * X_FG_.inverse();
  // After the arm's own checks (reach, joint limits): the cell's envelope, the TCP target and the speeds.
  const auto outside = [&] {
    const std::string e = envelope_.violation(cmd, model_, X_FG_);
    if (!e.empty()) hold(std::string(to_string(cmd.mode)) + " refused: outside the envelope: " + e);
    return !e.empty();
  };
  switch (cmd.mode) {
    case ArmMode::Hold:
    case ArmMode::Stop:
      hold("");
      status_.mode = cmd.mode == ArmMode::Hold && current_.qd.isZero() ? ArmMode::Hold : ArmMode::Stop;
      return true;
    case ArmMode::Ptp: {
      Joints target = cmd.q;
      if (!cmd.joint_target) {
        const IkResult ik = model_.inverse(X_RF, current_.q);
        if (!ik.ok()) return hold(std::string("PTP refused: ") + to_string(ik.status) + ": " + ik.message), false;
        target = ik.q;
      }
      const std::string lim = model_.limits().violation(target);
      if (!lim.empty()) return hold("PTP refused: " + lim), false;
      if (!(cmd.speed_fraction > 0 && cmd.speed_fraction <= 1)) return hold("PTP refused: speed fraction outside (0, 1]"), false;
      if (outside()) return false;
      if (!current_.qd.isZero()) return hold("PTP refused: the arm is moving; STOP first"), false;
      ptp_.emplace(current_.q, target, model_.limits(), cmd.speed_fraction);
      t_ = 0;
      status_.mode = ArmMode::Ptp;
      return true;
    }
    case ArmMode::Lin: {
      if (!current_.qd.isZero()) return hold("LIN refused: the arm is moving; STOP first"), false;
      LinJointPath p = lin_joint_path(model_, current_.q, X_RF, cmd.lin, dt_);
      if (!p.ok()) return hold("LIN refused: " + p.message), false;
      if (outside()) return false;
      lin_ = std::move(p);
      lin_index_ = 0;
      status_.mode = ArmMode::Lin;
      return true;
    }
    case ArmMode::Track: {
      const IkResult ik = model_.inverse(X_RF, current_.q);
      if (!ik.ok()) return hold(std::string("TRACK refused: ") + to_string(ik.status) + ": " + ik.message), false;
      if (outside()) return false;
      track_ = cmd;
      track_age_ = std::isfinite(age_s) ? std::clamp(age_s, 0.0, kTrackExtrapolationS) : 0.0;
      status_.mode = ArmMode::Track;
      return true;
    }
  }
  return false;
}

void ArmController::undo_step() {
  if (!before_.valid || (before_.mode == ArmMode::Ptp && !ptp_) || (before_.mode == ArmMode::Lin && lin_.q.empty())) return;
  current_ = before_.current;
  t_ = before_.t;
  lin_index_ = before_.lin_index;
  status_.mode = before_.mode;
  status_.moving = !current_.qd.isZero();
  before_.valid = false;  // one step back, not two: the state before is not kept further
}

JointSample ArmController::step() {
  const JointLimits& L = model_.limits();
  before_ = Before{current_, t_, lin_index_, status_.mode, true};
  switch (status_.mode) {
    case ArmMode::Ptp:
      t_ += dt_;
      current_ = ptp_->at(t_);
      if (t_ >= ptp_->duration()) {
        current_.qd.setZero();
        status_.mode = ArmMode::Hold;
      }
      break;
    case ArmMode::Lin:
      if (++lin_index_ < lin_.q.size()) {
        const Joints q = lin_.q[lin_index_];
        current_.qd = (q - current_.q) / dt_;
        current_.q = q;
      } else {
        current_.qd.setZero();
        status_.mode = ArmMode::Hold;
      }
      break;
    case ArmMode::Track: {
      // The target now: moved on with its feed-forward twist since it was made (for at most
      // kTrackExtrapolationS without news). The step's correction aims at it and the feed-forward carries
      // the setpoint on with it over the step (aimed at the target a step later, the setpoint ran a step,
      // 1 ms on the simulator and 4 ms over RSI, ahead of the target).
      Transform X_RG = track_.X_RG;
      X_RG.translation() += track_.target_twist.head<3>() * track_age_;
      X_RG.linear() = rotation_exp(track_.target_twist.tail<3>() * track_age_) * X_RG.linear();
      // A target carried out of the envelope is held at its boundary, without feed-forward: the arm brakes
      // onto the boundary within its limits and stays in (stopping at the moment of crossing would let it
      // overshoot by its lag and braking distance).
      const std::string out = envelope_.tcp_violation(X_RG.translation());
      const bool clamped = !out.empty();
      if (clamped) {
        X_RG.translation() = X_RG.translation().cwiseMax(envelope_.tcp_min).cwiseMin(envelope_.tcp_max);
        status_.message = "TRACK target held at the envelope: " + out;
      }
      // The flange's feed-forward: the TCP's twist moved to the flange origin.
      const Transform X_RF = X_RG * X_FG_.inverse();
      Vec6 ff = clamped ? Vec6::Zero() : Vec6(track_.target_twist);
      ff.head<3>() += ff.tail<3>().cross(X_RF.translation() - X_RG.translation());
      const TrackStep s = track_step(model_, current_.q, X_RF, track_.lin, dt_, ff);
      track_age_ = std::min(track_age_ + dt_, kTrackExtrapolationS);
      if (!s.ok()) {
        hold("TRACK stopped: " + s.message);
        break;
      }
      // Joint accelerations stay within limits too.
      Joints qd = (s.q - current_.q) / dt_;
      for (int i = 0; i < 6; ++i) {
        const double dv = L.max_acceleration[i] * dt_;
        qd[i] = std::clamp(qd[i], current_.qd[i] - dv, current_.qd[i] + dv);
      }
      current_.q += qd * dt_;
      current_.qd = qd;
      break;
    }
    case ArmMode::Stop: {
      // Path-maintaining stop (a controller's STOP 1/STOP 2 ramp): all joints brake together, in the time
      // the slowest to stop at its acceleration limit needs, so the joint velocities keep their ratios and
      // the TCP runs out along its path's tangent. Each joint braking at its own limit instead bends the
      // path (the joints stop one by one): near a belt, the fingers swing into it.
      double T = 0;
      for (int i = 0; i < 6; ++i) T = std::max(T, std::abs(current_.qd[i]) / L.max_acceleration[i]);
      const double scale = T <= dt_ ? 0.0 : (T - dt_) / T;
      current_.qd *= scale;
      current_.q += current_.qd * dt_;
      if (scale == 0.0) status_.mode = ArmMode::Hold;
      break;
    }
    case ArmMode::Hold:
      current_.qd.setZero();
      break;
  }
  for (int i = 0; i < 6; ++i) current_.q[i] = std::clamp(current_.q[i], L.lower[i], L.upper[i]);
  status_.moving = !current_.qd.isZero();
  return current_;
}

}  // namespace vgrip
