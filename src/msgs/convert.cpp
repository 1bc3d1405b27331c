#include "vgrip/msgs/convert.hpp"

#include <tuple>

#include <algorithm>

namespace vgrip::msgs {

void to_lcm(const Transform& X, double* m16) { transform_to_row_major(X, m16); }

Transform from_lcm(const double* m16, const char* what) { return transform_from_row_major(m16, what); }

image_t to_lcm(const GrayImage& img, std::int64_t utime, std::int64_t seq) {
  image_t m;
  m.utime = utime;
  m.seq = seq;
  m.width = img.width;
  m.height = img.height;
  m.stride = img.width;
  m.pixel_format = image_t::PIXEL_MONO8;
  m.size = static_cast<int32_t>(img.pixels.size());
  m.data = img.pixels;
  return m;
}

GrayImage from_lcm(const image_t& m) {
  if (m.pixel_format != image_t::PIXEL_MONO8) throw std::invalid_argument("image_t: only mono8 converts to GrayImage");
  GrayImage g(m.width, m.height);
  for (int y = 0; y < m.height; ++y)
    std::copy_n(m.data.begin() + static_cast<long>(y) * m.stride, m.width, g.pixels.begin() + static_cast<long>(y) * m.width);
  return g;
}

namespace {
const ArmMode kModes[] = {ArmMode::Hold, ArmMode::Stop, ArmMode::Ptp, ArmMode::Lin, ArmMode::Track};
}

std::int8_t to_lcm_mode(ArmMode m) {
  for (int i = 0; i < 5; ++i)
    if (kModes[i] == m) return static_cast<std::int8_t>(i);  // MODE_HOLD = 0 ... MODE_TRACK = 4
  return arm_command_t::MODE_HOLD;
}

ArmCommand from_lcm(const arm_command_t& m) {
  ArmCommand c;
  c.mode = m.mode >= 0 && m.mode <= 4 ? kModes[m.mode] : ArmMode::Hold;
  c.joint_target = m.target_kind == arm_command_t::TARGET_JOINTS;
  if (!c.joint_target && c.mode != ArmMode::Hold && c.mode != ArmMode::Stop) c.X_RG = from_lcm(m.X_RG, "X_RG");
  for (int i = 0; i < 6; ++i) c.q[i] = m.q[i], c.target_twist[i] = m.target_twist[i];
  if (m.max_joint_speed_frac > 0) c.speed_fraction = m.max_joint_speed_frac;
  if (m.max_speed_mps > 0) c.lin.v = m.max_speed_mps;
  if (m.max_angular_speed_rps > 0) c.lin.w = m.max_angular_speed_rps;
  return c;
}

arm_command_t to_lcm(const ArmCommand& c, std::int64_t utime, std::int64_t seq) {
  arm_command_t m{};
  m.utime = utime;
  m.seq = seq;
  m.mode = to_lcm_mode(c.mode);
  m.target_kind = c.joint_target ? arm_command_t::TARGET_JOINTS : arm_command_t::TARGET_POSE;
  to_lcm(c.X_RG, m.X_RG);
  for (int i = 0; i < 6; ++i) m.q[i] = c.q[i], m.target_twist[i] = c.target_twist[i];
  m.max_speed_mps = c.lin.v;
  m.max_angular_speed_rps = c.lin.w;
  m.max_joint_speed_frac = c.speed_fraction;
  m.gripper = arm_command_t::GRIPPER_KEEP;
  m.features_seq = -1;
  m.features_utime = 0;
  return m;
}

namespace {
std::string mismatch(const char* field, long claimed, std::size_t actual) {
  if (claimed < 0 || static_cast<std::size_t>(claimed) != actual)
    return std::string(field) + " = " + std::to_string(claimed) + " but holds " + std::to_string(actual);
  return "";
}
}  // namespace

std::string length_mismatch(const image_t& m) { return mismatch("size", m.size, m.data.size()); }

std::string length_mismatch(const stereo_image_t& m) {
  std::string e = length_mismatch(m.c1);
  if (!e.empty()) return "c1." + e;
  e = length_mismatch(m.c2);
  return e.empty() ? "" : "c2." + e;
}

std::string length_mismatch(const arm_status_t&) { return ""; }
std::string length_mismatch(const arm_command_t&) { return ""; }
std::string length_mismatch(const conveyor_t&) { return ""; }
std::string length_mismatch(const cell_t& m) {
  for (const auto& [name, n] : {std::pair{"width", m.width.size()}, std::pair{"height", m.height.size()},
                                std::pair{"intrinsics", m.intrinsics.size()}, std::pair{"X_FC", m.X_FC.size()}}) {
    const std::string e = mismatch(name, m.num_cameras, n);
    if (!e.empty()) return e;
  }
  for (const auto& k : m.intrinsics)
    if (k.size() != 5) return "intrinsics: a row of " + std::to_string(k.size()) + " numbers, not 5";
  for (const auto& X : m.X_FC)
    if (X.size() != 16) return "X_FC: a row of " + std::to_string(X.size()) + " numbers, not 16";
  return "";
}
std::string length_mismatch(const features_t& m) { return mismatch("num_features", m.num_features, m.features.size()); }
std::string length_mismatch(const grip_status_t& m) {
  for (const auto& p : m.path_p_R)
    if (p.size() != 3) return "path_p_R: a row of " + std::to_string(p.size()) + " numbers, not 3";
  return mismatch("num_path", m.num_path, m.path_p_R.size());
}

std::string length_mismatch(const health_t& m) {
  for (const auto& [what, claimed, actual] :
       {std::make_tuple("num_reasons", m.num_reasons, m.reasons.size()), std::make_tuple("num_reasons (counts)", m.num_reasons, m.reason_counts.size()),
        std::make_tuple("num_drops (channels)", m.num_drops, m.drop_channel.size()), std::make_tuple("num_drops (reasons)", m.num_drops, m.drop_reason.size()),
        std::make_tuple("num_drops (counts)", m.num_drops, m.drop_count.size()), std::make_tuple("num_inputs", m.num_inputs, m.input_channel.size()),
        std::make_tuple("num_inputs (accepted)", m.num_inputs, m.input_accepted.size()),
        std::make_tuple("num_inputs (resyncs)", m.num_inputs, m.input_resyncs.size()),
        std::make_tuple("num_inputs (utimes)", m.num_inputs, m.input_last_utime.size())}) {
    const std::string e = mismatch(what, claimed, actual);
    if (!e.empty()) return e;
  }
  return "";
}

std::string length_mismatch(const sim_truth_t& m) {
  std::string e = mismatch("num_parts", m.num_parts, m.part_ids.size());
  if (e.empty()) e = mismatch("num_parts (X_RW)", m.num_parts, m.X_RW.size());
  for (std::size_t i = 0; e.empty() && i < m.X_RW.size(); ++i) e = mismatch("X_RW[i] (16)", 16, m.X_RW[i].size());
  if (e.empty()) e = mismatch("num_contacts", m.num_contacts, m.contact_with.size());
  if (e.empty()) e = mismatch("num_contacts (depths)", m.num_contacts, m.contact_depth_m.size());
  return e;
}

}  // namespace vgrip::msgs
