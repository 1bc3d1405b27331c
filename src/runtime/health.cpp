#include "vgrip/runtime/health.hpp"

#include <spdlog/spdlog.h>

namespace vgrip::runtime {

void Health::reject(msgs::Reject why, const std::string& channel, const std::string& detail) {
  ++rejected_;
  last_error_ = channel + ": " + detail;
  if (reasons_[why]++ == 0)
    spdlog::warn("{}: rejected a message on {} ({}): {} (further ones are counted, not logged)", node_, channel,
                 msgs::to_string(why), detail);
}

std::int64_t Health::count(msgs::Reject why) const {
  const auto it = reasons_.find(why);
  return it == reasons_.end() ? 0 : it->second;
}

health_t Health::to_lcm(std::int64_t utime, std::int64_t seq) const {
  health_t h;
  h.utime = utime;
  h.seq = seq;
  h.node = node_;
  h.received = received_;
  h.rejected = rejected_;
  h.late = late_;
  for (const auto& [r, n] : reasons_) {
    h.reasons.push_back(msgs::to_string(r));
    h.reason_counts.push_back(n);
  }
  h.num_reasons = static_cast<int32_t>(h.reasons.size());
  h.last_error = last_error_;
  return h;
}

}  // namespace vgrip::runtime
