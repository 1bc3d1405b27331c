// A recorded LCM log (lcm-logger's format, `vgrip demo --record`) for the viewer: indexed once (the file
// offset of the first event of every 0.25 s of log time), then read on demand, so memory stays bounded
// however long the log (an hour with images is tens of GB) and images are read only when their time comes.
// The scene at a time t is rebuilt from the events of [t - window, t]: a seek and a play reach the same
// scene: what is older than the window is forgotten while playing too (Scene::forget_before).
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "vgrip/view/scene.hpp"

namespace vgrip::view {

struct LogEvent {
  std::int64_t timestamp_us = 0;
  std::string channel;
  std::vector<std::uint8_t> data;
};

class LogPlayer {
 public:
  /// Opens and indexes the log; `progress` is told the fraction read (0..1) now and then; `on_event`, if
  /// given, sees every event of the channels matched by `scan` during indexing (a summary of the log).
  /// Throws std::runtime_error when the file cannot be read or holds no event. A log cut short or damaged
  /// ends at the last whole event (truncated() says so).
  explicit LogPlayer(const std::string& path, std::function<void(double)> progress = {},
                     std::function<bool(const std::string&)> scan = {}, std::function<void(const LogEvent&)> on_event = {},
                     double window_s = 2.0);
  ~LogPlayer();
  LogPlayer(const LogPlayer&) = delete;
  LogPlayer& operator=(const LogPlayer&) = delete;

  std::int64_t start_us() const { return start_us_; }
  double duration_s() const { return 1e-6 * static_cast<double>(end_us_ - start_us_); }
  std::int64_t events() const { return events_; }
  bool truncated() const { return truncated_; }
  std::size_t index_entries() const { return index_.size(); }

  /// The scene at log time t_s (seconds from the first event, clamped to the log): cleared, then fed the
  /// events of the window before t_s.
  void seek(double t_s, Scene& scene);
  /// Plays on from the last position to t_s: feeds the events in between (t_s before the last position:
  /// a seek).
  void advance(double t_s, Scene& scene);
  double position_s() const { return 1e-6 * static_cast<double>(pos_us_ - start_us_); }

 private:
  struct Entry {
    std::int64_t timestamp_us;
    long long offset;
  };
  /// Reads the event at the file's position into ev, its data when `all` or *want says so (else skipped);
  /// false at the end or on damage.
  bool read_event(LogEvent& ev, const std::function<bool(const std::string&)>* want, bool all, long long* offset_before = nullptr);
  void feed_until(std::int64_t until_us, Scene& scene);

  std::FILE* f_ = nullptr;
  long long size_ = 0;
  std::vector<Entry> index_;
  std::int64_t start_us_ = 0, end_us_ = 0, events_ = 0, pos_us_ = 0;
  bool truncated_ = false;
  double window_s_;
  LogEvent pending_;
  bool has_pending_ = false;
};

}  // namespace vgrip::view
