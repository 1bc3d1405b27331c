#include "vgrip/robot/envelope.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace vgrip {

namespace {
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}
}  // namespace

void Envelope::validate() const {
  for (int i = 0; i < 3; ++i)
    if (!(std::isfinite(tcp_min[i]) && std::isfinite(tcp_max[i]) && tcp_min[i] < tcp_max[i]))
      throw std::invalid_argument("envelope: the TCP box must have finite min < max on every axis (axis " + std::to_string(i) + ")");
  if (!(max_speed_mps > 0 && max_angular_speed_rps > 0 && max_joint_speed_frac > 0 && max_joint_speed_frac <= 1))
    throw std::invalid_argument("envelope: speed limits must be positive (joint fraction in (0, 1])");
}

std::string Envelope::tcp_violation(const Vec3& p) const {
  static const char* axis = "xyz";
  if (!p.allFinite()) return "TCP target is not finite";
  for (int i = 0; i < 3; ++i) {
    if (p[i] < tcp_min[i]) return std::string("TCP ") + axis[i] + " = " + num(p[i]) + " m below the envelope's " + num(tcp_min[i]);
    if (p[i] > tcp_max[i]) return std::string("TCP ") + axis[i] + " = " + num(p[i]) + " m above the envelope's " + num(tcp_max[i]);
  }
  return "";
}

std::string Envelope::speed_violation(const ArmCommand& c) const {
  switch (c.mode) {
    case ArmMode::Hold:
    case ArmMode::Stop: return "";
    case ArmMode::Ptp:
      if (!(c.speed_fraction <= max_joint_speed_frac)) return "PTP speed fraction " + num(c.speed_fraction) + " above the envelope's " + num(max_joint_speed_frac);
      return "";
    case ArmMode::Lin:
    case ArmMode::Track:
      if (!(c.lin.v <= max_speed_mps)) return "TCP speed limit " + num(c.lin.v) + " m/s above the envelope's " + num(max_speed_mps);
      if (!(c.lin.w <= max_angular_speed_rps))
        return "TCP angular speed limit " + num(c.lin.w) + " rad/s above the envelope's " + num(max_angular_speed_rps);
      if (c.mode == ArmMode::Track) {
        if (!(c.target_twist.head<3>().norm() <= max_speed_mps))
          return "TRACK target moving at " + num(c.target_twist.head<3>().norm()) + " m/s, above the envelope's " + num(max_speed_mps);
        if (!(c.target_twist.tail<3>().norm() <= max_angular_speed_rps))
          return "TRACK target turning at " + num(c.target_twist.tail<3>().norm()) + " rad/s, above the envelope's " + num(max_angular_speed_rps);
      }
      return "";
  }
  return "unknown mode";
}

std::string Envelope::violation(const ArmCommand& c, const ArmModel& arm, const Transform& X_FG) const {
  if (c.mode == ArmMode::Hold || c.mode == ArmMode::Stop) return "";
  const std::string e = speed_violation(c);
  if (!e.empty()) return e;
  const bool joints = c.mode == ArmMode::Ptp && c.joint_target;
  return tcp_violation(joints ? Vec3((arm.forward(c.q) * X_FG).translation()) : Vec3(c.X_RG.translation()));
}

}  // namespace vgrip
