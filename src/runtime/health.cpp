#include "vgrip/runtime/health.hpp"

#include "vgrip/health_t.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>

namespace vgrip::runtime {

void Health::input(const std::string& channel) { inputs_.try_emplace(channel); }

void Health::accepted(const std::string& channel, std::int64_t utime, std::int64_t steady_us) {
  Input& in = inputs_[channel];
  ++in.accepted;
  in.last_utime = utime;
  in.last_steady_us = steady_us;
}

void Health::reject(msgs::Reject why, const std::string& channel, const std::string& detail) {
  ++rejected_;
  ++reasons_[why];
  inputs_[channel].last_drop = why;
  last_error_ = channel + ": " + detail;
  if (drops_[{channel, why}]++ == 0)
    spdlog::warn("{}: rejected a message on {} ({}): {} (further ones are counted, not logged)", node_, channel,
                 msgs::to_string(why), detail);
}

void Health::event(const std::string& what, const std::string& detail, bool log) {
  last_error_ = what + ": " + detail;
  if (events_[what]++ == 0 && log) spdlog::warn("{}: {}: {} (further ones are counted, not logged)", node_, what, detail);
}

std::int64_t Health::event_count(const std::string& what) const {
  const auto it = events_.find(what);
  return it == events_.end() ? 0 : it->second;
}

void Health::resynced(const std::string& channel, const std::string& detail) {
  ++inputs_[channel].resyncs;
  spdlog::warn("{}: {} {}", node_, channel, detail);
}

std::int64_t Health::count(msgs::Reject why) const {
  const auto it = reasons_.find(why);
  return it == reasons_.end() ? 0 : it->second;
}

std::int64_t Health::count(const std::string& channel, msgs::Reject why) const {
  const auto it = drops_.find({channel, why});
  return it == drops_.end() ? 0 : it->second;
}

std::int64_t Health::resyncs(const std::string& channel) const {
  const auto it = inputs_.find(channel);
  return it == inputs_.end() ? 0 : it->second.resyncs;
}

std::string Health::stalled(std::int64_t steady_us, std::int64_t after_us) const {
  std::string s;
  for (const auto& [ch, in] : inputs_) {
    if (in.last_steady_us != INT64_MIN && steady_us - in.last_steady_us < after_us) continue;
    char buf[96];
    if (in.last_steady_us == INT64_MIN)
      std::snprintf(buf, sizeof buf, ": nothing accepted yet");
    else
      std::snprintf(buf, sizeof buf, ": nothing accepted for %.1f s", 1e-6 * static_cast<double>(steady_us - in.last_steady_us));
    s += (s.empty() ? "" : "; ") + ch + buf;
    if (in.last_drop != msgs::Reject::None) s += std::string(" (last drop: ") + msgs::to_string(in.last_drop) + ")";
  }
  return s;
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
  for (const auto& [what, n] : events_) {
    h.reasons.push_back(what);
    h.reason_counts.push_back(n);
  }
  h.num_reasons = static_cast<int32_t>(h.reasons.size());
  for (const auto& [key, n] : drops_) {
    h.drop_channel.push_back(key.first);
    h.drop_reason.push_back(msgs::to_string(key.second));
    h.drop_count.push_back(n);
  }
  h.num_drops = static_cast<int32_t>(h.drop_count.size());
  for (const auto& [ch, in] : inputs_) {
    h.input_channel.push_back(ch);
    h.input_accepted.push_back(in.accepted);
    h.input_resyncs.push_back(in.resyncs);
    h.input_last_utime.push_back(in.last_utime);
  }
  h.num_inputs = static_cast<int32_t>(h.input_channel.size());
  h.last_error = last_error_;
  return h;
}

}  // namespace vgrip::runtime
