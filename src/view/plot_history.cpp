#include "vgrip/view/plot_history.hpp"

#include <nlohmann/json.hpp>
#include <algorithm>
#include <cmath>
#include <limits>

namespace vgrip::view {

namespace {
constexpr float kNone = std::numeric_limits<float>::quiet_NaN();
}

PlotHistory::PlotHistory(double dt_s) : dt_(dt_s) {}

void PlotHistory::add(double t_s, const PlotSample& s) {
  if (!(t_s >= 0) || !std::isfinite(t_s)) return;
  const std::size_t b = static_cast<std::size_t>(t_s / dt_);
  if (b + 1 < v_.size()) return;  // older than what is kept
  v_.resize(std::max(v_.size(), b + 1), {kNone, kNone, kNone, kNone});
  std::array<float, 4>& e = v_[b];
  const auto put = [](float& slot, const std::optional<double>& x) {
    if (x) slot = static_cast<float>(*x);
  };
  put(e[0], s.tracked_mm);
  put(e[1], s.predicted_mm);
  put(e[2], s.target_mm);
  if (s.latency_ms && s.latency_features_seq != last_latency_seq_) {
    e[3] = static_cast<float>(*s.latency_ms);
    last_latency_seq_ = s.latency_features_seq;
  }
}

std::string PlotHistory::json(double t_s, double window_s) const {
  nlohmann::json j = {{"type", "history"}, {"t", t_s}, {"window_s", window_s}};
  const char* names[] = {"tracked", "predicted", "target", "latency"};
  for (const char* n : names) j[n] = nlohmann::json::array();
  if (!v_.empty() && t_s >= 0) {
    const std::size_t last = std::min(v_.size() - 1, static_cast<std::size_t>(t_s / dt_));
    const std::size_t first = t_s > window_s ? static_cast<std::size_t>((t_s - window_s) / dt_) : 0;
    for (std::size_t b = first; b <= last; ++b)
      for (int k = 0; k < 4; ++k)
        if (!std::isnan(v_[b][k])) j[names[k]].push_back({(static_cast<double>(b) + 1) * dt_, v_[b][k]});
  }
  return j.dump();
}

}  // namespace vgrip::view
