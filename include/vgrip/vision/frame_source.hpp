// One camera as vgrip's camera node reads it: a live one (a V4L2 device, /dev/videoN or its index, or a
// GStreamer pipeline ending in appsink, through OpenCV) or a recording (what ImageSequence reads: a video,
// a printf pattern, a folder, a glob) played at a set rate. Every frame comes as an 8-bit grey image with
// its exposure time on CLOCK_REALTIME in microseconds, the clock every vgrip node stamps `utime` from:
// the driver's timestamp where a V4L2 device gives one, else the time the frame arrived less the
// configured latency; a recording's frame is exposed when it is due.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "vgrip/camera/clock.hpp"
#include "vgrip/camera/image.hpp"

namespace vgrip {

enum class SourceKind { Device, Gstreamer, Recording };

struct SourceFrame {
  GrayImage image;
  std::int64_t exposure_us = 0;  ///< CLOCK_REALTIME
  std::int64_t index = 0;        ///< frames this source gave before it
  bool driver_time = false;      ///< exposure from the driver's timestamp (not arrival less latency)
};

struct FrameSourceConfig {
  double fps = 30;        ///< a recording's rate; asked of a device (which may not give it)
  double latency_s = 0;   ///< arrival minus exposure, where the driver gives no timestamp
};

class FrameSource {
 public:
  /// spec: "/dev/videoN" or "N" (V4L2), a GStreamer pipeline (has a '!'), else a recording. std::runtime_error
  /// naming it when it does not open, std::invalid_argument on a bad configuration.
  explicit FrameSource(const std::string& spec, const FrameSourceConfig& cfg = {});
  ~FrameSource();
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;
  /// A recording's frame k is due at t0 + k / fps: two recordings started at the same t0 stay paired.
  /// Without it, the first call to next() starts the clock.
  void start(std::chrono::steady_clock::time_point t0);
  /// The next frame, waiting for it (a recording: until it is due); nullopt at the end of a recording or
  /// a pipeline. std::runtime_error when the source fails (a device unplugged, a file unreadable).
  std::optional<SourceFrame> next();
  /// From another thread: a recording waiting for its next frame's time gives up (next() returns nullopt).
  void interrupt();
  SourceKind kind() const;
  const std::string& spec() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vgrip
