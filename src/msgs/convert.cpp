#include "vgrip/msgs/convert.hpp"

namespace vgrip::msgs {

void to_lcm(const Transform& X, double* m16) { transform_to_row_major(X, m16); }

Transform from_lcm(const double* m16, const char* what) { return transform_from_row_major(m16, what); }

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
std::string length_mismatch(const arm_command_t& m) { return mismatch("auth_size", m.auth_size, m.auth.size()); }
std::string length_mismatch(const features_t& m) { return mismatch("num_features", m.num_features, m.features.size()); }
std::string length_mismatch(const grip_status_t&) { return ""; }

std::string length_mismatch(const health_t& m) {
  std::string e = mismatch("num_reasons", m.num_reasons, m.reasons.size());
  return e.empty() ? mismatch("num_reasons (counts)", m.num_reasons, m.reason_counts.size()) : e;
}

std::string length_mismatch(const sim_truth_t& m) {
  std::string e = mismatch("num_parts", m.num_parts, m.part_ids.size());
  if (e.empty()) e = mismatch("num_parts (X_RW)", m.num_parts, m.X_RW.size());
  for (std::size_t i = 0; e.empty() && i < m.X_RW.size(); ++i) e = mismatch("X_RW[i] (16)", 16, m.X_RW[i].size());
  return e;
}

}  // namespace vgrip::msgs
