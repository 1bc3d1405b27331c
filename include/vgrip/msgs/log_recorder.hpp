// Writes the traffic of an LCM instance to an LCM log file (the format of lcm-logger, readable by
// lcm-logplayer and file:// URLs): what `vgrip demo --record` keeps of a run over memq://, which
// lcm-logger cannot reach, and what a replayed node publishes.
#pragma once

#include <lcm/lcm.h>

#include <cstdint>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

namespace vgrip::msgs {

class LogRecorder {
 public:
  /// Records the channels matching the patterns (LCM's regular expressions; ".*": all; a channel that
  /// matches two patterns is written twice). Event timestamps come from `clock` (microseconds; default:
  /// the wall clock, as lcm-logger's).
  /// Throws std::runtime_error when the file cannot be written.
  LogRecorder(lcm::LCM& lcm, const std::string& path, const std::vector<std::string>& patterns,
              std::function<std::int64_t()> clock = {});
  ~LogRecorder();
  LogRecorder(const LogRecorder&) = delete;
  LogRecorder& operator=(const LogRecorder&) = delete;
  std::int64_t written() const { return written_; }

 private:
  static void on_c_message(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  lcm::LCM& lcm_;
  std::unique_ptr<lcm::LogFile> log_;
  std::function<std::int64_t()> clock_;
  std::vector<lcm_subscription_t*> subs_;
  std::int64_t written_ = 0;
};

}  // namespace vgrip::msgs
